//! Codyn `##` annotations in files without a time range (compared right after compile, at
//! t = 0, as Codyn's harness does) and malformed time ranges (E718), under `tensile test`.
use crate::common::{scratch, stderr, tensile};

/// Writes `src` as `NAME.cdn` in a scratch folder and runs `tensile test` on it.
fn test_text(name: &str, src: &str) -> std::process::Output {
    let dir = scratch(&format!("annotations_{name}"));
    let f = dir.join(format!("{name}.cdn"));
    std::fs::write(&f, src).unwrap();
    tensile(&["test", f.to_str().unwrap()])
}

#[test]
fn a_static_annotation_is_checked_and_a_wrong_one_fails() {
    // 1 + 2 is 3, not 4.
    let o = test_text("wrong", "# static test\n## 4\na = \"1 + 2\"\n");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("`a` at t=0: expected 4, got 3"), "{}", stderr(&o));
    assert!(stderr(&o).contains("0 passed, 1 failed, 0 without expectations"), "{}", stderr(&o));
    let o = test_text("right", "# static test\n## 3\na = \"1 + 2\"\n");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 passed, 0 failed, 0 without expectations"), "{}", stderr(&o));
    assert!(stderr(&o).contains("(1 annotated variables at t=0)"), "{}", stderr(&o));
}

#[test]
fn the_static_networks_pass_and_each_can_fail() {
    let o = tensile(&[
        "test",
        "tests/codyn/static_math.cdn",
        "tests/codyn/static_matrix.cdn",
        "tests/codyn/static_direct.cdn",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // 33 scalars; 57 matrix elements; 8 values of which w has 3 elements.
    let err = stderr(&o);
    assert!(err.contains("static_math.cdn (33 annotated variables at t=0)"), "{err}");
    assert!(err.contains("static_matrix.cdn (57 annotated variables at t=0)"), "{err}");
    assert!(err.contains("static_direct.cdn (8 annotated variables at t=0)"), "{err}");
    // A wrong element of a matrix product, a wrong direct value, a wrong built-in.
    let cases = [
        ("static_matrix", "## 14 32 32 77", "## 14 32 32 78", "`AAt[1,1]` at t=0: expected 78, got 77"),
        ("static_direct", "## 7\n  y = 0", "## 0\n  y = 0", "`b.y` at t=0: expected 0, got 7"),
        ("static_math", "## 512", "## 64", "`pr` at t=0: expected 64, got 512"),
    ];
    for (name, from, to, want) in cases {
        let src = std::fs::read_to_string(format!("tests/codyn/{name}.cdn")).unwrap();
        assert!(src.contains(from), "{name} has `{from}`");
        let o = test_text(name, &src.replacen(from, to, 1));
        assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{name}: {}", stderr(&o));
    }
}

#[test]
fn several_rows_without_a_range_fail() {
    let o = test_text("rows", "## 1\n## 2\nx = 1\n");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("`x` has 2 expected rows but the file has no `## from:step:to` time range"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn malformed_time_ranges_are_located_errors() {
    // (file text, what the message says, the line of the range)
    let cases = [
        ("## 0:0:1\n\n## 3\na = \"1 + 2\"\n", "need from <= to and a positive step", 1),
        ("# header\n## 1:0.1:0\n\n## 3\na = 3\n", "need from <= to and a positive step", 2),
        ("## 0:1\n\n## 3\na = 3\n", "a test range has three parts, from:step:to", 1),
        ("## 0:0.1:x\n\n## 3\na = 3\n", "`x` is not a number", 1),
        ("## 0:0.3:1\n\nx = 0\n", "not a whole number of steps of 0.3", 1),
        // Valid, but it attaches to `x` (no blank line), so the network has no range.
        ("## 0:0.1:1\nx = 0 | integrated\n", "is not the network's annotation", 1),
    ];
    for (i, (src, why, line)) in cases.iter().enumerate() {
        let name = format!("range{i}");
        let o = test_text(&name, src);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "case {i}: {err}");
        assert!(err.contains("[E718]") && err.contains(why), "case {i}: {err}");
        assert!(err.contains(&format!("{name}.cdn:{line}:1")), "case {i} located at line {line}: {err}");
        assert!(err.contains("its test time range is wrong"), "case {i}: {err}");
        assert!(err.contains("0 passed, 1 failed, 0 without expectations"), "case {i}: {err}");
    }
    // A valid range separated by a blank line is the network's.
    let o = test_text("range_ok", "## 0:0.1:0.2\n\n## 0\n## 0.1\n## 0.2\nx' = 1\nx = 0\n");
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn malformed_expected_rows_fail_instead_of_being_dropped() {
    // A row with a second value on a scalar, a typo in one row, a matrix row one short.
    let cases = [
        (
            "extra",
            "## 0:0.1:0.1\n\n## 0 5\n## 0.1 7\nx' = 1\nx = 0\n",
            "the expected row `## 0 5` has 2 values, `x` has 1",
        ),
        (
            "typo",
            "## 0:0.1:0.2\n\n## 0\n## 0.l\n## 0.2\nx' = 1\nx = 0\n",
            "the expected row `## 0.l` is not a row of numbers",
        ),
        ("short", "## 1 2 3\nm = \"[1, 2; 3, 4]\"\n", "the expected row `## 1 2 3` has 3 values, `m` has 4"),
    ];
    for (name, src, want) in cases {
        let o = test_text(name, src);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{name}: {}", stderr(&o));
    }
    // The same matrix with its four values passes (column-major: 1 3 2 4).
    let o = test_text("full", "## 1 3 2 4\nm = \"[1, 2; 3, 4]\"\n");
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_row_count_off_by_a_within_step_says_so() {
    // Euler, x = 0.25 - t: the step to 0.3 is shortened to the crossing at 0.25, so
    // 0:0.1:0.3 gives five rows (0, 0.1, 0.2, 0.25, 0.3), not four.
    let src = "## 0:0.1:0.3\n\nx' = -1\nx = 0.25\n## 0\n## 0\n## 0\n## 1\nc = 0\n\
               event when \"x < 0\" within 0.001 { set c = 1 }\n";
    let o = test_text("within_rows", src);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let want = "`c` has 4 expected rows, the range 0:0.1:0.3 gives 5 (a `within` event shortened a step";
    assert!(stderr(&o).contains(want), "{}", stderr(&o));
}

#[test]
fn a_file_without_expectations_that_does_not_load_fails() {
    // Named on the command line: loaded in full (an include cycle is E241).
    let dir = scratch("annotations_unannotated");
    let f = dir.join("self.cdn");
    std::fs::write(&f, "include \"self.cdn\"\nx = 1\n").unwrap();
    let o = tensile(&["test", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("E241"), "{}", stderr(&o));
    // In a folder: loaded too; a fragment whose only errors are unknown defines is skipped.
    let sub = dir.join("folder");
    std::fs::create_dir_all(&sub).unwrap();
    std::fs::write(sub.join("frag.cdn"), "x = \"@n + 1\"\n").unwrap();
    let o = tensile(&["test", sub.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(sub.join("bad.cdn"), "x = \"1 +\"\n").unwrap();
    let o = tensile(&["test", sub.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 failed, 1 without expectations"), "{}", stderr(&o));
}
