//! Summary goldens of coupled controllers: the values `tensile test` pins are those of
//! `tensile sim` (the other command, its summary.json), a value outside its tolerance fails
//! naming the field, and blessing keeps tolerances widened by hand.

use crate::common::{scratch, stderr, tensile};

fn summary_json(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Every shipped controller but gyroscopic (which needs its scenario's payload anchors) has
/// a summary golden whose duration is past the CPG learning phase.
#[test]
fn shipped_summary_goldens_pin_the_sim_values() {
    for c in ["awo_cpg", "hopf_cpg", "hybrid", "ik1", "ik2", "reactive", "sine"] {
        let g = format!("cdn/controllers/{c}.summary.toml");
        let t: toml::Table = std::fs::read_to_string(&g).unwrap().parse().unwrap();
        assert!(t["duration"].as_float().unwrap() > 50.0, "{g}");
    }
    // The reactive golden's numbers are the summary of `tensile sim` over its duration.
    let t: toml::Table = std::fs::read_to_string("cdn/controllers/reactive.summary.toml").unwrap().parse().unwrap();
    let d = t["duration"].as_float().unwrap();
    let dir = scratch("summary-golden-sim");
    let o = tensile(&[
        "sim",
        "cdn/controllers/reactive.cdn",
        "--duration",
        &d.to_string(),
        "-o",
        dir.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary_json(&dir);
    for field in ["distance", "heading_error_deg", "motor_energy_j"] {
        let pinned = t["fields"][field]["value"].as_float().unwrap();
        let sim = s[field].as_f64().unwrap();
        assert!((pinned - sim).abs() <= 1e-9 * sim.abs().max(1.0), "{field}: golden {pinned}, sim {sim}");
    }
    assert!(s["distance"].as_f64().unwrap() > 10.0, "the reactive controller rolls");
}

/// A copy of reactive.cdn (with the library on the include path) and its summary golden.
fn controller_copy(dir: &std::path::Path) -> std::path::PathBuf {
    let lib = std::fs::canonicalize("cdn/lib").unwrap();
    let text = std::fs::read_to_string("cdn/controllers/reactive.cdn").unwrap();
    let text = text.replace("include \"../lib/", &format!("include \"{}/", lib.display()));
    let c = dir.join("r.cdn");
    std::fs::write(&c, text).unwrap();
    c
}

#[test]
fn a_value_outside_its_tolerance_fails_and_bless_keeps_tolerances() {
    let dir = scratch("summary-golden-judge");
    let c = controller_copy(&dir);
    let g = dir.join("r.summary.toml");
    let cs = c.to_str().unwrap();
    let o = tensile(&["test", "--bless", cs]);
    assert!(o.status.success(), "{}", stderr(&o));
    let blessed = std::fs::read_to_string(&g).unwrap();
    assert!(blessed.contains("duration = 80.0") && blessed.contains("distance = { value = "), "{blessed}");
    assert!(tensile(&["test", cs]).status.success());
    // A short run pins its distance; shift it by twice its tolerance: the test fails.
    let t: toml::Table = blessed.parse().unwrap();
    let (v, tol) =
        (t["fields"]["distance"]["value"].as_float().unwrap(), t["fields"]["distance"]["tol"].as_float().unwrap());
    let shifted = format!("duration = 80.0\n[fields]\ndistance = {{ value = {:?}, tol = {tol:?} }}\n", v + 2.0 * tol);
    std::fs::write(&g, &shifted).unwrap();
    let o = tensile(&["test", cs]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned() + &stderr(&o);
    assert!(out.contains("distance = ") && out.contains("is outside"), "{out}");
    // Widened by hand to 3 tolerances it passes, and a bless keeps that width.
    let wide =
        format!("duration = 80.0\n[fields]\ndistance = {{ value = {:?}, tol = {:?} }}\n", v + 2.0 * tol, 3.0 * tol);
    std::fs::write(&g, &wide).unwrap();
    assert!(tensile(&["test", cs]).status.success());
    assert!(tensile(&["test", "--bless", cs]).status.success());
    let again: toml::Table = std::fs::read_to_string(&g).unwrap().parse().unwrap();
    assert_eq!(again["fields"]["distance"]["tol"].as_float(), Some(3.0 * tol));
    assert_eq!(again["fields"]["distance"]["value"].as_float(), Some(v));
    assert!(again["fields"].get("motor_energy_j").is_none(), "bless keeps the fields chosen");
    // A field that is not a summary field is E831, named with a suggestion.
    std::fs::write(&g, "duration = 5.0\n[fields]\ndistanse = { value = 1.0, tol = 0.1 }\n").unwrap();
    let o = tensile(&["test", cs]);
    assert_ne!(o.status.code(), Some(0));
    assert!(stderr(&o).contains("E831") && stderr(&o).contains("`distance`"), "{}", stderr(&o));
    std::fs::write(&g, "duration = -1\n").unwrap();
    assert!(stderr(&tensile(&["test", cs])).contains("E830"));
}
