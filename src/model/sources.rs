//! Statements that read other files: `include`/`require`, `import ... as`, and file inputs.
//!
//! Owns: the include search path (the including file's directory, then `TENSILE_PATH`, then
//! `CODYN_IMPORT_PATH`, colon-separated), include cycle detection, import namespaces (a node
//! at the network level, template names `name.x` inside `templates {}`), and reading the
//! tables of `input "name" type "file"` (a header row, a `t` or `time` column, columns
//! separated by commas, tabs or spaces). Errors E240-E249.

use super::build::{canonical, Builder, MAX_INCLUDE_DEPTH};
use super::tree::Target;
use crate::diagnostic::Diagnostic;
use crate::source::Span;
use crate::syntax::ast::*;
use std::path::{Path, PathBuf};

impl Builder<'_> {
    pub(super) fn include(&mut self, path: &Text, once: bool, t: Target) {
        let Some(names) = self.expand(path) else { return };
        for e in names {
            let Some(resolved) = self.find_include(&e.text, path.span) else { continue };
            let canon = canonical(&resolved);
            if self.includes.contains(&canon) {
                let chain = self.include_names.join(" -> ");
                self.errors.push(
                    Diagnostic::error(
                        "E241",
                        format!("include cycle: `{}` is already being included", e.text),
                        path.span,
                    )
                    .label("included again here")
                    .note(format!("include chain: {chain} -> {}", resolved.display())),
                );
                continue;
            }
            if once && self.required.contains(&canon) {
                continue;
            }
            if self.includes.len() >= MAX_INCLUDE_DEPTH {
                self.errors.push(
                    Diagnostic::error("E242", format!("includes nested deeper than {MAX_INCLUDE_DEPTH}"), path.span)
                        .label("too deep"),
                );
                return;
            }
            if !self.paste_budget(path.span) {
                return;
            }
            self.required.push(canon.clone());
            self.include_file(&resolved, canon, path.span, t);
        }
    }

    /// Counts one include paste against the `includes` budget; E285 (once) when over.
    fn paste_budget(&mut self, at: Span) -> bool {
        self.pastes += 1;
        let limit = self.limits.includes;
        if self.pastes <= limit {
            return true;
        }
        if self.pastes == limit + 1 {
            self.errors.push(super::limits::exceeded("includes", "include pastes", self.pastes, limit, at));
        }
        false
    }

    pub(super) fn include_file(&mut self, resolved: &Path, canon: PathBuf, at: Span, t: Target) {
        let id = match self.map.read(resolved, crate::source::MAX_SOURCE_BYTES) {
            Ok(id) => id,
            Err(err) => {
                self.errors.push(read_error(&err, at, "included here"));
                return;
            }
        };
        match crate::syntax::parse_file(self.map, id) {
            Ok(file) => {
                self.includes.push(canon);
                self.include_names.push(resolved.display().to_string());
                if let Target::Node(n) = t {
                    self.tree.nodes[n].doc.extend(file.doc.iter().cloned());
                }
                // Included items land in the current scope (same define frame), as Codyn pastes them.
                for item in &file.items {
                    self.item(item, t);
                }
                self.includes.pop();
                self.include_names.pop();
            }
            Err(mut ds) => self.errors.append(&mut ds),
        }
    }

    /// The including file's directory, the working directory, then `TENSILE_PATH`, then
    /// `CODYN_IMPORT_PATH` (colon-separated lists of directories), Codyn's installed
    /// library folders and tensile's `cdn/lib` (codyn-selectors.md 8).
    pub(super) fn find_include(&mut self, name: &str, at: Span) -> Option<PathBuf> {
        let here =
            self.map.file(at.file).map(|f| f.path.parent().unwrap_or(Path::new("")).to_path_buf()).unwrap_or_default();
        // An absolute name is itself (`join` keeps it); then the file's directory, the working
        // directory, TENSILE_PATH, CODYN_IMPORT_PATH, then Codyn's installed library folders.
        let mut dirs = vec![here, PathBuf::from(".")];
        for var in ["TENSILE_PATH", "CODYN_IMPORT_PATH"] {
            if let Ok(v) = std::env::var(var) {
                dirs.extend(v.split(':').filter(|s| !s.is_empty()).map(PathBuf::from));
            }
        }
        if let Ok(v) = std::env::var("XDG_DATA_HOME") {
            dirs.push(PathBuf::from(v).join("codyn-3.0/library"));
        }
        let system = std::env::var("XDG_DATA_DIRS").unwrap_or_else(|_| "/usr/local/share:/usr/share".into());
        dirs.extend(system.split(':').filter(|s| !s.is_empty()).map(|d| PathBuf::from(d).join("codyn-3.0/library")));
        // Last, the library folders of the load options (tensile's shipped `cdn/lib`), so a
        // controller anywhere can `include "robot.cdn"`.
        dirs.extend(self.library.iter().cloned());
        let found = dirs.iter().map(|d| d.join(name)).find(|p| p.exists() && !p.is_dir());
        if found.is_none() {
            let dir = dirs.iter().map(|d| d.join(name)).find(|p| p.is_dir());
            let (message, label) = match &dir {
                Some(d) => (format!("`{name}` is a directory ({}), not a file", d.display()), "a directory"),
                None => (format!("cannot find `{name}`"), "not found"),
            };
            self.errors.push(
                Diagnostic::error("E240", message, at)
                    .label(label)
                    .hint("files are looked up next to the including file, then in the working directory, TENSILE_PATH and CODYN_IMPORT_PATH (colon-separated), Codyn's installed library (XDG data folders, codyn-3.0/library), then tensile's own cdn/lib"),
            );
        }
        found
    }
}

/// A parsed table: times and named columns.
struct Table {
    names: Vec<String>,
    times: Vec<f64>,
    columns: Vec<Vec<f64>>,
}

fn parse_table(text: &str) -> Result<Table, String> {
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#'));
    let split = |l: &str| -> Vec<String> {
        l.split(|c: char| c == ',' || c == '\t' || c == ' ')
            .filter(|s| !s.is_empty())
            .map(|s| s.trim().to_string())
            .collect()
    };
    let header = split(lines.next().ok_or("the file is empty")?);
    let tcol = header.iter().position(|h| h == "t" || h == "time").ok_or("the header has no `t` or `time` column")?;
    let mut times = Vec::new();
    let mut columns = vec![Vec::new(); header.len() - 1];
    for (row, l) in lines.enumerate() {
        let cells = split(l);
        if cells.len() != header.len() {
            return Err(format!("row {} has {} cells, the header {}", row + 2, cells.len(), header.len()));
        }
        let nums: Result<Vec<f64>, _> = cells.iter().map(|c| c.parse::<f64>()).collect();
        let nums = nums.map_err(|_| format!("row {} holds a cell that is not a number", row + 2))?;
        if times.last().is_some_and(|&t: &f64| nums[tcol] <= t) {
            return Err(format!("row {}: times must increase", row + 2));
        }
        times.push(nums[tcol]);
        let mut k = 0;
        for (i, v) in nums.into_iter().enumerate() {
            if i != tcol {
                columns[k].push(v);
                k += 1;
            }
        }
    }
    if times.is_empty() {
        return Err("the file has no rows".into());
    }
    let names = header.into_iter().enumerate().filter(|(i, _)| *i != tcol).map(|(_, h)| h).collect();
    Ok(Table { names, times, columns })
}

impl Builder<'_> {
    /// `import "file.cdn" as "name"` at node level: the file's contents in a child node.
    pub(super) fn import(&mut self, path: &Text, name: &Text, t: Target) {
        let Target::Node(n) = t else { return };
        let Some(file) = self.read_cdn(path) else { return };
        let Some(ns) = self.expand(name).and_then(|mut v| v.pop()) else { return };
        let child = self.tree.child_or_new(n, &ns.text, name.span);
        self.tree.nodes[child].import = true;
        let (canon, shown) = file.1;
        self.includes.push(canon);
        self.include_names.push(shown);
        let prefix = match self.template_prefix.last() {
            Some(p) => format!("{p}.{}", ns.text),
            None => ns.text.clone(),
        };
        self.template_prefix.push(prefix);
        for item in &file.0.items {
            self.item(item, Target::Node(child));
        }
        self.template_prefix.pop();
        self.includes.pop();
        self.include_names.pop();
    }

    /// `import "file.cdn" as "name"` inside `templates {}`: the file's nodes (and its own
    /// templates) become templates `name.node`.
    pub(super) fn import_templates(&mut self, path: &Text, name: &Text, prefix: &str) {
        let Some(file) = self.read_cdn(path) else { return };
        let Some(ns) = self.expand(name).and_then(|mut v| v.pop()) else { return };
        let full = if prefix.is_empty() { ns.text } else { format!("{prefix}.{}", ns.text) };
        let (canon, shown) = file.1;
        self.includes.push(canon);
        self.include_names.push(shown);
        let items: Vec<Item> = file
            .0
            .items
            .iter()
            .filter(|i| matches!(i.kind, ItemKind::Node(_) | ItemKind::Edge(_) | ItemKind::Templates(_)))
            .cloned()
            .collect();
        self.register_templates(&items, &full);
        self.includes.pop();
        self.include_names.pop();
    }

    /// `include` inside `templates {}`: the file's nodes and edges become templates.
    pub(super) fn include_templates(&mut self, path: &Text, once: bool, prefix: &str) {
        let Some((file, (canon, shown))) = self.read_cdn(path) else { return };
        if once && self.required.contains(&canon) {
            return;
        }
        self.required.push(canon.clone());
        self.includes.push(canon);
        self.include_names.push(shown);
        self.register_templates(&file.items, prefix);
        self.includes.pop();
        self.include_names.pop();
    }

    /// Finds, reads and parses a `.cdn` file named by `path` (no cycles).
    fn read_cdn(&mut self, path: &Text) -> Option<(File, (PathBuf, String))> {
        let e = self.expand(path)?.pop()?;
        let resolved = self.find_include(&e.text, path.span)?;
        let canon = canonical(&resolved);
        if self.includes.contains(&canon) {
            let chain = self.include_names.join(" -> ");
            self.errors.push(
                Diagnostic::error("E241", format!("import cycle: `{}` is already being read", e.text), path.span)
                    .label("imported again here")
                    .note(format!("chain: {chain} -> {}", resolved.display())),
            );
            return None;
        }
        if self.includes.len() >= MAX_INCLUDE_DEPTH {
            self.errors.push(
                Diagnostic::error("E242", format!("imports nested deeper than {MAX_INCLUDE_DEPTH}"), path.span)
                    .label("too deep"),
            );
            return None;
        }
        let id = match self.map.read(&resolved, crate::source::MAX_SOURCE_BYTES) {
            Ok(id) => id,
            Err(err) => {
                self.errors.push(read_error(&err, path.span, "imported here"));
                return None;
            }
        };
        match crate::syntax::parse_file(self.map, id) {
            Ok(f) => Some((f, (canon, resolved.display().to_string()))),
            Err(mut ds) => {
                self.errors.append(&mut ds);
                None
            }
        }
    }

    /// `input "name" type "file" { settings { path = "data.txt" interpolate = "false" } }`.
    pub(super) fn file_input(&mut self, name: &Text, kind: &Text, settings: &[(Text, Value)], t: Target, span: Span) {
        let Target::Node(n) = t else { return };
        if kind.raw != "file" {
            self.errors.push(
                Diagnostic::error("E245", format!("unknown input type `{}`", kind.raw), kind.span)
                    .label("unknown type")
                    .hint("tensile reads `type \"file\"` inputs"),
            );
            return;
        }
        let (mut path, mut interpolate, mut repeat) = (None, true, true);
        for (k, v) in settings {
            let v = v.pick(0);
            let flag = !matches!(v.raw.to_ascii_lowercase().as_str(), "false" | "0" | "no");
            match k.raw.as_str() {
                "path" => path = Some(v.clone()),
                "interpolate" => interpolate = flag,
                "repeat" => repeat = flag,
                other => {
                    let mut d = Diagnostic::error("E246", format!("unknown input setting `{other}`"), k.span)
                        .label("unknown setting");
                    d.hint = crate::diagnostic::did_you_mean(other, ["path", "interpolate", "repeat"]);
                    self.errors.push(d);
                }
            }
        }
        let Some(path) = path else {
            self.errors.push(
                Diagnostic::error("E246", "a file input needs `settings { path = \"...\" }`", span).label("no path"),
            );
            return;
        };
        let Some(file) = self.find_include(&path.raw, path.span) else { return };
        let table = crate::source::read_text(&file, crate::source::MAX_SOURCE_BYTES)
            .map_err(|e| e.to_string())
            .and_then(|t| parse_table(&t));
        let table = match table {
            Ok(t) => t,
            Err(msg) => {
                self.errors.push(
                    Diagnostic::error(
                        "E247",
                        format!("cannot use `{}` as an input table: {msg}", file.display()),
                        path.span,
                    )
                    .label("bad table"),
                );
                return;
            }
        };
        let Some(ns) = self.expand(name).and_then(|mut v| v.pop()) else { return };
        let k = self.inputs.len() as u32;
        let child = self.tree.child_or_new(n, &ns.text, name.span);
        for (c, col) in table.names.iter().enumerate() {
            let fixed = Some(crate::ir::Expr::Input(k, c as u32));
            let var = super::tree::TVar {
                name: col.clone(),
                value: None,
                flags: Default::default(),
                span: path.span,
                doc: vec![],
                constraint: None,
                fixed,
                applied: None,
            };
            self.tree.nodes[child].vars.push(var);
        }
        self.inputs.push(crate::model::network::FileInput {
            times: table.times,
            columns: table.columns,
            interpolate,
            repeat,
            span,
        });
        let _ = Path::new("");
    }
}

/// An include or import that could not be read: E240 when the system refused, else the
/// reading error's own code (not a regular file, too large, not UTF-8), with the `include`
/// that named it as a second place.
fn read_error(err: &crate::source::ReadError, at: Span, what: &str) -> Diagnostic {
    match err {
        crate::source::ReadError::Io { .. } => Diagnostic::error("E240", err.to_string(), at).label(what),
        crate::source::ReadError::NotUtf8 { .. } => Diagnostic::read(err, at).with_label(at, what),
        _ => Diagnostic::read(err, at).label(what),
    }
}
