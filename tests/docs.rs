//! The documentation is tested: every ```cdn example of docs/language.md runs and meets its
//! hand-computed `##` expectations (or fails with its stated code, or prints its stated
//! output), every subcommand has a section in docs/cli.md and examples in its `--help`, and
//! the cheap command lines of docs/cli.md run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const BIN: &str = env!("CARGO_BIN_EXE_tensile");

/// A fenced block of a Markdown file: its info string, first body line (1-based) and text.
struct Block {
    info: String,
    line: usize,
    body: String,
}

fn blocks(md: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    for (i, l) in md.lines().enumerate() {
        match open.take() {
            None => {
                if let Some(info) = l.strip_prefix("```") {
                    open = Some(Block { info: info.trim().to_string(), line: i + 2, body: String::new() });
                }
            }
            Some(mut b) => {
                if l.trim_end() == "```" {
                    out.push(b);
                } else {
                    b.body.push_str(l);
                    b.body.push('\n');
                    open = Some(b);
                }
            }
        }
    }
    assert!(open.is_none(), "an unclosed ``` block");
    out
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(Path::new(ROOT).join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

fn tensile_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN).current_dir(dir).args(args).env("NO_COLOR", "1").output().expect("run tensile")
}

/// Runs a `$ tensile ...` console line with `sh` in `dir`, `tensile` being the built binary.
fn shell_in(dir: &Path, line: &str) -> Output {
    let bin_dir = Path::new(BIN).parent().expect("bin dir");
    let path = format!("{}:{}", bin_dir.display(), std::env::var("PATH").unwrap_or_default());
    Command::new("sh").current_dir(dir).arg("-c").arg(line).env("PATH", path).env("NO_COLOR", "1").output().expect("sh")
}

/// The number of annotated elements in an example: the numbers in the first row of each
/// block of `##` number rows (the `## from:step:to` range has colons and does not count).
fn expected_elements(src: &str) -> usize {
    let mut n = 0;
    let mut in_block = false;
    for l in src.lines() {
        let row =
            l.trim().strip_prefix("##").filter(|r| !r.contains(':')).map(|r| r.split_whitespace().collect::<Vec<_>>());
        let numeric = row.as_ref().is_some_and(|r| !r.is_empty() && r.iter().all(|x| x.parse::<f64>().is_ok()));
        if numeric && !in_block {
            n += row.map_or(0, |r| r.len());
        }
        in_block = numeric;
    }
    n
}

/// Checks one ```cdn example; returns a failure message, if any.
fn check_example(dir: &Path, b: &Block, console: Option<&Block>) -> Option<String> {
    let file = format!("example_{}.cdn", b.line);
    std::fs::write(dir.join(&file), &b.body).expect("write example");
    let at = format!("docs/language.md:{}", b.line);
    if let Some(code) = b.info.strip_prefix("cdn,fails=") {
        let o = tensile_in(dir, &["check", &file]);
        let (_, err) = text(&o);
        return (o.status.code() != Some(1) || !err.contains(code))
            .then(|| format!("{at}: expected a failure with {code}, got exit {:?}:\n{err}", o.status.code()));
    }
    let o = tensile_in(dir, &["test", &file]);
    let (_, err) = text(&o);
    if !o.status.success() || !err.contains("1 passed, 0 failed, 0 without expectations") {
        return Some(format!("{at}: `tensile test` did not pass it (exit {:?}):\n{err}", o.status.code()));
    }
    // Every `##` block of numbers must have reached a variable (a matrix counts its elements).
    let want = expected_elements(&b.body);
    // (`N annotated variables at t=0` when the example has no time range.)
    if !err.contains(&format!("({want} annotated variables)"))
        && !err.contains(&format!("({want} annotated variables at t=0)"))
    {
        return Some(format!("{at}: {want} annotated elements expected, `tensile test` says:\n{err}"));
    }
    let c = console?;
    let mut lines = c.body.lines();
    let cmd = lines.next().and_then(|l| l.strip_prefix("$ ")).expect("a console block starts with `$ tensile`");
    let expected: String = lines.map(|l| format!("{l}\n")).collect();
    let o = shell_in(dir, &cmd.replace("example.cdn", &file));
    let (out, err) = text(&o);
    (!o.status.success() || out != expected)
        .then(|| format!("docs/language.md:{}: `{cmd}` printed\n{out}{err}\nexpected\n{expected}", c.line))
}

#[test]
fn language_examples_pass() {
    let md = read("docs/language.md");
    let bs = blocks(&md);
    let dir = scratch("docs_language");
    let mut fails = Vec::new();
    let mut count = 0;
    for (i, b) in bs.iter().enumerate() {
        // Auxiliary files (included networks, data tables): ```cdn file=NAME or ```text file=NAME.
        if let Some(name) = b.info.split_once("file=").map(|(_, n)| n.trim()) {
            std::fs::write(dir.join(name), &b.body).expect("write auxiliary file");
            continue;
        }
        if !(b.info == "cdn" || b.info.starts_with("cdn,fails=")) {
            assert!(!b.info.starts_with("cdn"), "docs/language.md:{}: unknown block kind `{}`", b.line, b.info);
            continue;
        }
        count += 1;
        let console = bs.get(i + 1).filter(|c| c.info == "console" && c.body.starts_with("$ tensile"));
        if let Some(f) = check_example(&dir, b, console) {
            fails.push(f);
        }
    }
    assert!(fails.is_empty(), "{} of {count} examples fail:\n\n{}", fails.len(), fails.join("\n\n"));
    assert!(count >= 30, "only {count} examples");
}

/// The subcommands `tensile --help` lists (its `Commands:` section, without `help`).
fn subcommands() -> Vec<String> {
    let o = tensile_in(Path::new(ROOT), &["--help"]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let section = text.split("Commands:").nth(1).expect("a Commands: section").split("\n\n").next().unwrap_or("");
    section.lines().filter_map(|l| l.split_whitespace().next()).filter(|n| *n != "help").map(str::to_string).collect()
}

#[test]
fn every_subcommand_is_documented_with_examples() {
    let md = read("docs/cli.md");
    let names = subcommands();
    assert!(names.len() >= 10, "{names:?}");
    for name in &names {
        assert!(md.contains(&format!("## `tensile {name}")), "docs/cli.md has no section `## `tensile {name}`");
        let o = tensile_in(Path::new(ROOT), &[name, "--help"]);
        let (out, _) = text(&o);
        assert!(o.status.success(), "tensile {name} --help");
        assert!(
            out.contains("Examples:") && out.contains(&format!("tensile {name}")),
            "`tensile {name} --help`:\n{out}"
        );
    }
}

/// The subcommands whose doc examples are cheap enough to run here.
const RUNNABLE: [&str; 10] =
    ["check", "run", "test", "ports", "sim", "sweep", "optimize", "plot", "view", "completions"];

#[test]
fn cli_examples_run() {
    let md = read("docs/cli.md");
    let dir = scratch("docs_cli");
    for d in ["cdn", "models", "tests"] {
        std::os::unix::fs::symlink(Path::new(ROOT).join(d), dir.join(d)).expect("symlink");
    }
    let mut ran = Vec::new();
    for b in blocks(&md).iter().filter(|b| b.info == "console") {
        for (k, l) in b.body.lines().enumerate() {
            let Some(cmd) = l.strip_prefix("$ tensile ") else { continue };
            let sub = cmd.split_whitespace().next().unwrap_or("");
            if !RUNNABLE.contains(&sub) {
                continue;
            }
            // A line may state its exit code: `$ tensile check bad.cdn   # exit 1`.
            let want = l.split_once("# exit ").map(|(_, c)| c.trim().parse::<i32>().expect("exit code")).unwrap_or(0);
            let o = shell_in(&dir, &l[2..]);
            let (out, err) = text(&o);
            assert_eq!(o.status.code(), Some(want), "docs/cli.md:{}: `{l}`\n{out}\n{err}", b.line + k);
            ran.push(sub.to_string());
        }
    }
    for sub in RUNNABLE {
        assert!(ran.iter().any(|r| r == sub), "docs/cli.md runs no `tensile {sub}` example");
    }
}

#[test]
fn completions_name_the_subcommands() {
    let o = tensile_in(Path::new(ROOT), &["completions", "bash"]);
    let (out, _) = text(&o);
    assert!(o.status.success());
    for name in subcommands() {
        assert!(out.contains(&name), "the bash script does not mention `{name}`");
    }
    assert!(out.contains("complete -F"), "a bash completion function is registered");
    for shell in ["zsh", "fish", "powershell", "elvish"] {
        let o = tensile_in(Path::new(ROOT), &["completions", shell]);
        assert!(o.status.success() && o.stdout.len() > 500, "{shell}");
    }
    let bad = tensile_in(Path::new(ROOT), &["completions", "tcsh"]);
    assert_eq!(bad.status.code(), Some(2), "an unknown shell is a usage error");
    assert!(bad.stdout.is_empty());
}
