//! Plots: the SVG and PNG files are valid and show the trace's data where the axes say.
//!
//! Checks are independent of the renderer: a trace made here (a unit circle, x = cos t,
//! z = sin t, with known extreme rows), the SVG parsed as XML, the data-to-pixel map recovered
//! from the tick labels' text and positions, the PNG decoded by the `png` crate.

use crate::common::{scratch, stderr, tensile};
use tensile::trace::csv::read as parse_trace;
use tensile::trace::plot::{outputs, standard, to_svg, Figure, Panel, Series};

const ROWS: usize = 101;

/// Row i: t = 2π i / 100, the centre of mass on the unit circle, two rest lengths and two
/// commanded rest lengths (inner string 0, outer string 12) that are linear in t.
fn circle_csv() -> String {
    let mut s = String::from("time,com.x,com.y,com.z,string0.rest,string12.rest,\"robot.strings.target[0,0]\",\"robot.strings.target[12,0]\"\n");
    for i in 0..ROWS {
        let t = std::f64::consts::TAU * i as f64 / (ROWS - 1) as f64;
        let (x, z) = (t.cos(), t.sin());
        s.push_str(&format!("{t},{x},0.4,{z},0.45,0.53,{},{}\n", 0.4 + 0.01 * t, 0.5 - 0.01 * t));
    }
    s
}

/// (x, y) pixel pairs of a polyline.
fn points(node: roxmltree::Node) -> Vec<(f64, f64)> {
    node.attribute("points")
        .unwrap()
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

/// The linear map value → pixel of one axis, from its first and last tick labels.
fn axis_map(panel: roxmltree::Node, class: &str, coord: &str) -> impl Fn(f64) -> f64 {
    let ticks: Vec<(f64, f64)> = panel
        .descendants()
        .filter(|n| n.attribute("class") == Some(class))
        .map(|n| (n.text().unwrap().parse::<f64>().unwrap(), n.attribute(coord).unwrap().parse::<f64>().unwrap()))
        .collect();
    assert!(ticks.len() >= 2, "{class}: {ticks:?}");
    let ((v0, p0), (v1, p1)) = (ticks[0], ticks[ticks.len() - 1]);
    let slope = (p1 - p0) / (v1 - v0);
    move |v| p0 + (v - v0) * slope
}

fn series(doc: &roxmltree::Document) -> Vec<(String, Vec<(f64, f64)>)> {
    doc.descendants()
        .filter(|n| n.attribute("class") == Some("series"))
        .map(|n| (n.attribute("data-name").unwrap().to_string(), points(n)))
        .collect()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn trajectory_svg_puts_every_row_where_the_axes_say() {
    let table = parse_trace(&circle_csv()).unwrap();
    let svg = to_svg(&standard::trajectory(&table, None).unwrap());
    let doc = roxmltree::Document::parse(&svg).expect("valid XML");
    let lines = series(&doc);
    assert_eq!(lines.len(), 1);
    let pts = &lines[0].1;
    assert_eq!(pts.len(), ROWS, "one point per trace row");
    let panel = doc.descendants().find(|n| n.attribute("class") == Some("panel")).unwrap();
    let (mx, mz) = (axis_map(panel, "xtick", "x"), axis_map(panel, "ytick", "y"));
    // Tick labels carry at most a few digits, so allow 0.15 px plus the labels' rounding.
    let tol = 0.6;
    // Row 0 is (1, 0), row 25 (0, 1), row 50 (-1, 0), row 75 (0, -1), the last row (1, 0).
    for (row, x, z) in [(0, 1.0, 0.0), (25, 0.0, 1.0), (50, -1.0, 0.0), (75, 0.0, -1.0), (ROWS - 1, 1.0, 0.0)] {
        assert!(close(pts[row].0, mx(x), tol) && close(pts[row].1, mz(z), tol), "row {row}: {:?}", pts[row]);
    }
    // Seen from above: z grows downward.
    assert!(mz(1.0) > mz(-1.0));
    // Equal scale: the circle is as wide as it is tall in pixels.
    let width = pts.iter().map(|p| p.0).fold(f64::MIN, f64::max) - pts.iter().map(|p| p.0).fold(f64::MAX, f64::min);
    let height = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max) - pts.iter().map(|p| p.1).fold(f64::MAX, f64::min);
    assert!(close(width, height, 0.5), "width {width} px, height {height} px");
    // Start and end markers at rows 0 and the last.
    let start = doc.descendants().find(|n| n.tag_name().name() == "circle" && n.attribute("class") == Some("marker"));
    let cx: f64 = start.unwrap().attribute("cx").unwrap().parse().unwrap();
    assert!(close(cx, mx(1.0), tol));
    assert_eq!(svg, to_svg(&standard::trajectory(&table, None).unwrap()), "deterministic");
}

#[test]
fn sim_plots_split_phases_at_t_learn_from_the_manifest() {
    let dir = scratch("plot_phases");
    std::fs::write(dir.join("trace.csv"), circle_csv()).unwrap();
    std::fs::write(dir.join("manifest.json"), r#"{"defines": {"t_learn": "3", "n": "36"}}"#).unwrap();
    let files = tensile::session::plots::sim_plots(&dir).unwrap();
    assert_eq!(files, vec![dir.join("trajectory.svg"), dir.join("outputs.svg")]);
    // Rows with t < 3: t = 2π i / 100 < 3 ⇔ i < 47.75, so rows 0..=47.
    let learning = (0..ROWS).filter(|&i| std::f64::consts::TAU * i as f64 / 100.0 < 3.0).count();
    assert_eq!(learning, 48);
    let text = std::fs::read_to_string(dir.join("trajectory.svg")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let lines = series(&doc);
    assert_eq!(lines.iter().map(|l| l.1.len()).collect::<Vec<_>>(), vec![learning, ROWS - learning]);
    let colors: Vec<&str> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("series"))
        .map(|n| n.attribute("stroke").unwrap())
        .collect();
    assert_ne!(colors[0], colors[1], "the phases have different colours");
    // outputs.svg: inner and outer panels, one commanded rest length each, the switch marked.
    let text = std::fs::read_to_string(dir.join("outputs.svg")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let panels: Vec<_> = doc.descendants().filter(|n| n.attribute("class") == Some("panel")).collect();
    assert_eq!(panels.len(), 2);
    for (p, value_at_0) in panels.iter().zip([0.4, 0.5]) {
        let line = p.descendants().find(|n| n.attribute("class") == Some("series")).unwrap();
        let pts = points(line);
        assert_eq!(pts.len(), ROWS);
        let (mt, my) = (axis_map(*p, "xtick", "x"), axis_map(*p, "ytick", "y"));
        assert!(close(pts[0].0, mt(0.0), 0.6) && close(pts[0].1, my(value_at_0), 0.6), "{:?}", pts[0]);
        let vline = p.descendants().find(|n| n.attribute("class") == Some("vline")).unwrap();
        let x: f64 = vline.attribute("x1").unwrap().parse().unwrap();
        assert!(close(x, mt(3.0), 0.6), "switch at t = 3 s: {x} px");
    }
    let again = tensile::session::plots::sim_plots(&dir).unwrap();
    assert_eq!(std::fs::read_to_string(&again[1]).unwrap(), text, "same trace, same bytes");
}

#[test]
fn plot_command_writes_svg_and_png() {
    let dir = scratch("plot_cli");
    let trace = dir.join("circle.csv");
    std::fs::write(&trace, circle_csv()).unwrap();
    let t = trace.to_str().unwrap();
    let o = tensile(&["plot", t, "--x", "com.x", "--y", "com.z", "--equal", "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "-q prints nothing");
    let text = std::fs::read_to_string(dir.join("circle.svg")).expect("default output beside the trace");
    let doc = roxmltree::Document::parse(&text).unwrap();
    assert_eq!(series(&doc)[0].1.len(), ROWS);
    // Globs: com.* picks com.x, com.y, com.z against time.
    let out = dir.join("com.svg");
    let o = tensile(&["plot", t, "--y", "com.*", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let doc_text = std::fs::read_to_string(&out).unwrap();
    let names: Vec<String> = series(&roxmltree::Document::parse(&doc_text).unwrap()).into_iter().map(|s| s.0).collect();
    assert_eq!(names, ["com.x", "com.y", "com.z"]);
    assert!(doc_text.contains("time (s)") && doc_text.contains("value (m)"), "axes labelled with units");
    // A trace written after `--y` (which takes several values) is still the trace.
    let out2 = dir.join("com2.svg");
    let o = tensile(&["plot", "--y", "com.*", t, "-o", out2.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out2).unwrap(), doc_text.as_bytes());
    let o = tensile(&["plot", "--y", "com.*"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no trace given"), "{}", stderr(&o));
    // PNG: signature, size, more than one colour.
    let png_path = dir.join("com.png");
    let o = tensile(&["plot", t, "--y", "com.x", "com.z", "-o", png_path.to_str().unwrap(), "--size", "640x480"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let bytes = std::fs::read(&png_path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().expect("a buffer size")];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (640, 480));
    let px = info.color_type.samples();
    let mut colours: Vec<&[u8]> = buf[..info.buffer_size()].chunks(px).collect();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 10, "{} colours", colours.len());
}

#[test]
fn bad_plot_input_is_a_clean_error() {
    let dir = scratch("plot_bad");
    let good = dir.join("good.csv");
    std::fs::write(&good, circle_csv()).unwrap();
    let g = good.to_str().unwrap();
    let cases: Vec<(Vec<String>, i32, &str)> = vec![
        (vec!["plot".into(), dir.join("none.csv").display().to_string()], 1, "none.csv"),
        (vec!["plot".into(), g.into(), "--y".into(), "com.q".into()], 2, "did you mean `com."),
        (vec!["plot".into(), g.into(), "-o".into(), dir.join("x.pdf").display().to_string()], 2, ".svg or .png"),
        (vec!["plot".into(), g.into(), "--x".into(), "com.*".into()], 2, "matches 3 columns"),
    ];
    let empty = dir.join("empty.csv");
    std::fs::write(&empty, "time,com.x\n").unwrap();
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "time,com.x\n0,1\n0.1,oops\n").unwrap();
    let wide = dir.join("wide.csv");
    let names: Vec<String> = (0..10).map(|i| format!("string{i}.tension")).collect();
    std::fs::write(&wide, format!("time,{}\n0{}\n", names.join(","), ",1".repeat(10))).unwrap();
    let more = [
        (vec!["plot".into(), wide.display().to_string()], 2, "choose some with --y"),
        (vec!["plot".into(), empty.display().to_string()], 1, "empty"),
        (vec!["plot".into(), bad.display().to_string()], 1, "line 3, column 2 (`com.x`): `oops` is not a number"),
    ];
    for (args, code, needle) in cases.into_iter().chain(more) {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = tensile(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(needle) && !err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(!dir.join("x.pdf").exists());
}

#[test]
fn sim_plot_of_a_short_run_has_one_point_per_row() {
    let dir = scratch("plot_sim");
    let o = tensile(&["sim", "--duration", "0.5", "--plot", "-q", "-o", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let trace = parse_trace(&std::fs::read_to_string(dir.join("trace.csv")).unwrap()).unwrap();
    let doc_text = std::fs::read_to_string(dir.join("trajectory.svg")).unwrap();
    let lines = series(&roxmltree::Document::parse(&doc_text).unwrap());
    assert_eq!(lines.iter().map(|l| l.1.len()).sum::<usize>(), trace.rows());
    let doc_text = std::fs::read_to_string(dir.join("outputs.svg")).unwrap();
    let lines = series(&roxmltree::Document::parse(&doc_text).unwrap());
    let targets = trace.columns.iter().filter(|c| c.starts_with("robot.strings.target[")).count();
    assert_eq!(targets, 36);
    assert_eq!(lines.len(), targets);
    assert!(lines.iter().all(|l| l.1.len() == trace.rows()));
    assert!(doc_text.contains("inner strings 0–11") && doc_text.contains("outer strings 12–35"));
}

#[test]
fn passive_outputs_and_phase_split_of_a_column_plot() {
    // Without controller columns, outputs.svg shows the strings' rest lengths.
    let csv: String =
        circle_csv().lines().map(|l| l.split(',').take(6).collect::<Vec<_>>().join(",")).collect::<Vec<_>>().join("\n");
    let table = parse_trace(&csv).unwrap();
    let fig = outputs::outputs(&table, None, None).unwrap();
    assert!(fig.title.contains("rest lengths"), "{}", fig.title);
    let doc_text = to_svg(&fig);
    let lines = series(&roxmltree::Document::parse(&doc_text).unwrap());
    assert_eq!(lines.iter().map(|l| l.0.as_str()).collect::<Vec<_>>(), ["string 0", "string 12"]);
    // `tensile plot --x com.x --y com.z --phase-at 3`: rows before t = 3 s, then the rest.
    let opts = standard::ColumnPlot {
        x: table.index("com.x").unwrap(),
        ys: vec![table.index("com.z").unwrap()],
        phase_at: Some(3.0),
        size: (800, 600),
        ..Default::default()
    };
    let svg = to_svg(&standard::columns(&table, &opts).unwrap());
    let lines = series(&roxmltree::Document::parse(&svg).unwrap());
    assert_eq!(lines.iter().map(|l| l.1.len()).collect::<Vec<_>>(), vec![48, ROWS - 48]);
}

/// A trace with the plant columns of a real run (nodes, rest lengths, tensions) and `extra`
/// controller columns; row r, column k of the extras holds 0.3 + 0.01 k + 0.001 r.
fn plant_csv(extra: &[String]) -> String {
    let mut cols: Vec<String> =
        ["time", "com.x", "com.y", "com.z", "payload.x", "payload.vx"].map(String::from).to_vec();
    cols.extend((0..12).flat_map(|i| ["x", "y", "z"].map(|c| format!("node{i}.{c}"))));
    cols.extend((0..36).map(|i| format!("string{i}.rest")));
    cols.extend((0..36).map(|i| format!("string{i}.tension")));
    cols.extend(["contact.face", "strut0.wx", "bodies.max_speed"].map(String::from));
    let plant = cols.len();
    cols.extend(extra.iter().cloned());
    let header: Vec<String> = cols.iter().map(|c| format!("\"{c}\"")).collect();
    let mut s = header.join(",") + "\n";
    for r in 0..20 {
        let mut row: Vec<String> = vec![format!("{}", r as f64 * 0.05)];
        // Plant values: node coordinates 5 m away from anything a command would be; rest lengths 0.45 + 0.001 i.
        for c in &cols[1..plant] {
            let v = match c.strip_prefix("string").and_then(|x| x.strip_suffix(".rest")) {
                Some(i) => 0.45 + 0.001 * i.parse::<f64>().unwrap(),
                None => 5.0,
            };
            row.push(format!("{v}"));
        }
        row.extend((0..extra.len()).map(|k| format!("{}", 0.3 + 0.01 * k as f64 + 0.001 * r as f64)));
        s.push_str(&(row.join(",") + "\n"));
    }
    s
}

fn panels<'a>(doc: &'a roxmltree::Document) -> Vec<roxmltree::Node<'a, 'a>> {
    doc.descendants().filter(|n| n.attribute("class") == Some("panel")).collect()
}

fn texts(node: roxmltree::Node, class: &str) -> Vec<String> {
    node.descendants().filter(|n| n.attribute("class") == Some(class)).map(|n| n.text().unwrap().to_string()).collect()
}

/// The value at the first point of the series `name` of a panel, read back through the tick labels.
fn first_value(panel: roxmltree::Node, name: &str) -> f64 {
    let line = panel.descendants().find(|n| n.attribute("data-name") == Some(name)).unwrap_or_else(|| panic!("{name}"));
    let y = points(line)[0].1;
    let my = axis_map(panel, "ytick", "y");
    let (y0, y1) = (my(0.0), my(1.0));
    (y - y0) / (y1 - y0)
}

/// Extra controller columns, the panel titles, and each expected series with the extra column it shows.
type Case = (Vec<String>, Vec<&'static str>, Vec<(String, usize)>);

#[test]
fn outputs_plot_the_commands_of_whichever_port_the_controller_drives() {
    let inner: Vec<String> = (0..12).map(|i| format!("robot.inner.target[{i} 0]")).collect();
    let outer: Vec<String> = (0..24).map(|i| format!("robot.outer.target[{i} 0]")).collect();
    let heading: Vec<String> = (0..3).map(|i| format!("robot.heading[0 {i}]")).collect();
    let torque: Vec<String> = (0..3).map(|i| format!("robot.payload.torque[0 {i}]")).collect();
    let mut both = inner.clone();
    both.extend(outer.clone());
    let cases: Vec<Case> = vec![
        (inner.clone(), vec!["inner strings 0–11"], (0..12).map(|i| (format!("string {i}"), i)).collect()),
        (outer.clone(), vec!["outer strings 12–35"], (0..24).map(|i| (format!("string {}", 12 + i), i)).collect()),
        (
            both,
            vec!["inner strings 0–11", "outer strings 12–35"],
            (0..36).map(|i| (format!("string {i}"), i)).collect(),
        ),
        (
            [heading.clone(), torque.clone()].concat(),
            vec!["robot.payload.torque", "robot.heading"],
            (0..3).map(|i| (torque[i].clone(), 3 + i)).chain((0..3).map(|i| (heading[i].clone(), i))).collect(),
        ),
    ];
    for (extra, titles, expect) in cases {
        let table = parse_trace(&plant_csv(&extra)).unwrap();
        let svg = to_svg(&outputs::outputs(&table, None, None).unwrap());
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let names: Vec<String> = series(&doc).into_iter().map(|s| s.0).collect();
        assert!(names.iter().all(|n| !n.starts_with("node") && !n.contains(".rest")), "{names:?}");
        assert_eq!(names.len(), expect.len(), "{names:?}");
        let ps = panels(&doc);
        let got: Vec<String> = ps.iter().flat_map(|p| texts(*p, "panel-title")).collect();
        assert_eq!(got, titles);
        for (name, k) in &expect {
            let p = ps.iter().find(|p| p.descendants().any(|n| n.attribute("data-name") == Some(name))).unwrap();
            let v = first_value(*p, name);
            assert!(close(v, 0.3 + 0.01 * *k as f64, 0.003), "{name}: {v}");
        }
        if titles[0] == "robot.payload.torque" {
            assert!(texts(ps[0], "ylabel")[0].contains("N·m"), "torque has its unit");
        }
    }
    // No controller columns: the plant's 36 rest lengths, 0.45 + 0.001 i.
    let table = parse_trace(&plant_csv(&[])).unwrap();
    let fig = outputs::outputs(&table, None, None).unwrap();
    assert!(fig.title.starts_with("Passive run"), "{}", fig.title);
    let svg = to_svg(&fig);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(series(&doc).len(), 36);
    let ps = panels(&doc);
    assert!(close(first_value(ps[0], "string 0"), 0.45, 0.001));
    assert!(close(first_value(ps[1], "string 35"), 0.485, 0.001));
}

#[test]
fn passive_and_inner_target_runs_plot_rest_lengths_with_the_motor_range() {
    let model = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/models/icosahedron.toml")).unwrap();
    let motors: toml::Value = toml::from_str::<toml::Value>(&model).unwrap()["motors"].clone();
    let range = (motors["min_rest"].as_float().unwrap(), motors["max_rest"].as_float().unwrap());
    let dir = scratch("plot_ports");
    let cdn = dir.join("inner.cdn");
    let lib = concat!(env!("CARGO_MANIFEST_DIR"), "/cdn/lib/robot.cdn");
    let body = "node \"robot\" { node \"inner\" { target = \"zeros(12, 1) + 0.45 + 0.5 * robot.time\" | out } }";
    std::fs::write(&cdn, format!("include \"{lib}\"\n{body}\n")).unwrap();
    let (passive, driven) = (dir.join("passive"), dir.join("inner"));
    let runs = [
        vec!["sim", "--passive", "--duration", "0.2", "--plot", "-q", "-o", passive.to_str().unwrap()],
        vec!["sim", cdn.to_str().unwrap(), "--duration", "0.2", "--plot", "-q", "-o", driven.to_str().unwrap()],
    ];
    for (args, out, ylabel, n) in
        [(&runs[0], &passive, "rest length (m)", 36), (&runs[1], &driven, "commanded rest length (m)", 12)]
    {
        let o = tensile(args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let scene: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("scene.json")).unwrap()).unwrap();
        assert_eq!(scene["rest_range"], serde_json::json!([range.0, range.1]), "scene.json has the model's range");
        let text = std::fs::read_to_string(out.join("outputs.svg")).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let names: Vec<String> = series(&doc).into_iter().map(|s| s.0).collect();
        assert_eq!(names.len(), n, "{names:?}");
        assert!(names.iter().all(|s| s.starts_with("string ")), "{names:?}");
        let trace = parse_trace(&std::fs::read_to_string(out.join("trace.csv")).unwrap()).unwrap();
        let want = if n == 36 { trace.column("string0.rest") } else { trace.column("robot.inner.target[0,0]") };
        for p in panels(&doc) {
            assert_eq!(texts(p, "ylabel"), [ylabel]);
            // The band's edges sit at min_rest and max_rest on the panel's axis, and the legend says so.
            let my = axis_map(p, "ytick", "y");
            let edges: Vec<f64> = p
                .descendants()
                .filter(|e| e.attribute("class") == Some("band-edge"))
                .map(|e| e.attribute("y1").unwrap().parse().unwrap())
                .collect();
            assert_eq!(edges.len(), 2);
            assert!(close(edges[0], my(range.0), 0.6) && close(edges[1], my(range.1), 0.6), "{edges:?}");
            assert!(texts(p, "legend").iter().any(|l| l == "motor range 0.2–0.8 m"));
        }
        let first = first_value(panels(&doc)[0], "string 0");
        assert!(close(first, want.unwrap()[0], 0.002), "{first} against {:?}", &want.unwrap()[..2]);
        let title = texts(
            roxmltree::Document::parse(&std::fs::read_to_string(out.join("trajectory.svg")).unwrap()).unwrap().root(),
            "title",
        );
        assert!(title[0].contains("on flat, 0.2 s"), "{title:?}");
    }
}

/// Legend texts and their (x, y) positions.
fn legend_rows(doc: &roxmltree::Document) -> Vec<(String, f64, f64)> {
    doc.descendants()
        .filter(|n| n.attribute("class") == Some("legend"))
        .map(|n| {
            let at = |a: &str| n.attribute(a).unwrap().parse::<f64>().unwrap();
            (n.text().unwrap().to_string(), at("x"), at("y"))
        })
        .collect()
}

/// Every legend row lies on the canvas, its text (at 7.2 px a character) included.
fn assert_legend_inside(doc: &roxmltree::Document, (w, h): (f64, f64)) {
    for (text, x, y) in legend_rows(doc) {
        let right = x + 7.2 * text.chars().count() as f64;
        assert!(x >= 0.0 && right <= w && (0.0..=h - 9.0).contains(&y), "`{text}` at ({x}, {y}), right {right}");
    }
}

#[test]
fn many_series_fold_into_one_grey_legend_entry_inside_the_canvas() {
    let dir = scratch("plot_many");
    let trace = dir.join("rest.csv");
    std::fs::write(&trace, plant_csv(&[])).unwrap();
    let out = dir.join("rest.svg");
    let o = tensile(&["plot", trace.to_str().unwrap(), "--y", "string*.rest", "-o", out.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    assert_eq!(series(&doc).len(), 36, "every series is drawn");
    let rows: Vec<String> = legend_rows(&doc).into_iter().map(|r| r.0).collect();
    assert_eq!(rows, ["string0.rest", "string1.rest", "string2.rest", "33 more"]);
    // The coloured lines have different colours; the other 33 share the grey.
    let mut strokes: Vec<&str> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("series"))
        .map(|n| n.attribute("stroke").unwrap())
        .collect();
    strokes.sort();
    let grey = strokes.iter().filter(|&&c| strokes.iter().filter(|&&d| d == c).count() > 1).count();
    strokes.dedup();
    assert_eq!((strokes.len(), grey), (4, 33), "{strokes:?}");
    assert_legend_inside(&doc, (900.0, 600.0));
    // A single series needs no legend.
    let one = dir.join("one.svg");
    let o = tensile(&["plot", trace.to_str().unwrap(), "--y", "com.z", "-o", one.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(legend_rows(&roxmltree::Document::parse(&std::fs::read_to_string(&one).unwrap()).unwrap()).is_empty());
}

#[test]
fn a_legend_taller_than_its_panel_is_folded_and_long_labels_are_cut() {
    // 30 legend entries, one with a 90-character label, in a 300 px tall figure.
    let mut series: Vec<Series> =
        (0..30).map(|i| Series::new(format!("s{i}"), vec![0.0, 1.0], vec![0.0, i as f64], "#1f77b4")).collect();
    series[0].label = "x".repeat(90);
    let panel = Panel { series, ..Panel::default() };
    let fig = Figure { title: "t".into(), width: 640, height: 300, panels: vec![panel] };
    let doc_text = to_svg(&fig);
    let doc = roxmltree::Document::parse(&doc_text).unwrap();
    let rows = legend_rows(&doc);
    let area = doc.descendants().find(|n| n.attribute("class") == Some("plot-area")).unwrap();
    let at = |a: &str| area.attribute(a).unwrap().parse::<f64>().unwrap();
    let bottom = at("y") + at("height");
    assert!(rows.iter().all(|r| r.2 <= bottom), "every row beside the axes: {rows:?}");
    let last = &rows[rows.len() - 1].0;
    let folded: usize = last.strip_prefix("… and ").and_then(|r| r.strip_suffix(" more")).unwrap().parse().unwrap();
    assert_eq!(rows.len() - 1 + folded, 30, "shown rows and folded ones: {last}");
    assert!(rows[0].0.ends_with('…') && rows[0].0.chars().count() < 40, "{}", rows[0].0);
    assert_legend_inside(&doc, (640.0, 300.0));
}

#[test]
fn plot_help_gives_the_equal_scale_top_view_example() {
    let o = tensile(&["plot", "--help"]);
    let help = crate::common::stdout(&o);
    assert!(help.contains("--x com.x --y com.z --equal") && help.contains("trajectory.svg"), "{help}");
}
