//! The code's shape, held as tests: no module imports one that imports it
//! back (ARCHITECTURE.md describes the layers), no file over 600 lines and no
//! function over 80 without a comment saying why, and every "DESIGN §n" a
//! comment cites exists in docs/DESIGN.md.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 600;
const MAX_FN_LINES: usize = 80;
/// A comment with this word, on a function's line or in the three lines above
/// it, says why the function is long.
const LONG_WHY: &str = "long:";

/// The checkout whose `src/` is read: this one, or another named by
/// `FINGERCAL_STRUCTURE_ROOT` (to show what the tests say of an older tree).
fn root() -> PathBuf {
    std::env::var_os("FINGERCAL_STRUCTURE_ROOT")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")), PathBuf::from)
}

/// Every `.rs` file under `dir`, as paths relative to `src/`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

fn all_sources() -> Vec<(String, String)> {
    let src = root().join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    files
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/");
            (rel, std::fs::read_to_string(&p).unwrap())
        })
        .collect()
}

/// The module path of a file: `app/session/mod.rs` -> ["app", "session"],
/// `lib.rs` and `main.rs` -> [].
fn module_of(file: &str) -> Vec<String> {
    let stem = file.trim_end_matches(".rs");
    let mut parts: Vec<String> = stem.split('/').map(str::to_string).collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        parts.pop();
    }
    parts
}

/// The text without comments and string literals, so that a path in a doc
/// comment or a message is not read as an import.
fn code_only(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let mut in_str = false;
        let mut prev = ' ';
        let mut kept = String::new();
        let chars: Vec<char> = line.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            if !in_str && c == '/' && chars.get(i + 1) == Some(&'/') {
                break;
            }
            if c == '"' && prev != '\\' {
                in_str = !in_str;
            } else if !in_str {
                kept.push(c);
            }
            prev = if prev == '\\' && c == '\\' { ' ' } else { c };
            i += 1;
        }
        out.push_str(&kept);
        out.push('\n');
    }
    out
}

/// `a::{b, c::{d, e}}` -> `a::b`, `a::c::d`, `a::c::e`.
fn expand_use(tree: &str) -> Vec<String> {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else { return vec![tree.to_string()] };
    let prefix = &tree[..open];
    let inner = tree[open + 1..].trim_end().strip_suffix('}').unwrap_or(&tree[open + 1..]);
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (k, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..k]);
                start = k + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts.iter().filter(|p| !p.trim().is_empty()).flat_map(|p| expand_use(p)).map(|p| format!("{prefix}{p}")).collect()
}

/// The names each file re-exports (`pub use a::b::Name;`, `pub use a::{B as C}`):
/// file -> name -> the path it stands for.
type Reexports = BTreeMap<String, BTreeMap<String, String>>;

fn reexports_of(text: &str) -> BTreeMap<String, String> {
    let code = code_only(text);
    let mut out = BTreeMap::new();
    for stmt in code.split(';') {
        let t = stmt.trim_start();
        let Some(tree) = t.strip_prefix("pub use ").or_else(|| t.strip_prefix("pub(crate) use ")) else { continue };
        for path in expand_use(tree) {
            let (path, alias) = match path.split_once(" as ") {
                Some((p, a)) => (p.trim().to_string(), a.trim().to_string()),
                None => (path.trim().to_string(), path.rsplit("::").next().unwrap_or("").trim().to_string()),
            };
            if !alias.is_empty() && alias != "*" {
                out.insert(alias, path);
            }
        }
    }
    out
}

/// The file a path names, from the module `here`: the deepest module of it
/// that is a file of the tree, or, where the path then names an item that
/// module re-exports, the file the re-export leads to (followed to the
/// file that defines it). `crate::`, `super::`, `self::` and a child
/// module's name start it; anything else (another crate) names no file.
fn resolve(path: &str, here: &[String], modules: &BTreeMap<Vec<String>, String>, re: &Reexports) -> Option<String> {
    resolve_at(path, here, modules, re, 0)
}

fn resolve_at(
    path: &str,
    here: &[String],
    modules: &BTreeMap<Vec<String>, String>,
    re: &Reexports,
    depth: usize,
) -> Option<String> {
    let segs: Vec<String> = path
        .split("::")
        .map(|s| s.trim().chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect::<String>())
        .collect();
    let mut base: Vec<String> = here.to_vec();
    let mut k = 0;
    match segs.first().map(String::as_str) {
        Some("crate") => {
            base.clear();
            k = 1;
        }
        Some("super") | Some("self") => {
            while let Some(s) = segs.get(k).filter(|s| *s == "super" || *s == "self") {
                if s == "super" {
                    base.pop();
                }
                k += 1;
            }
        }
        Some(first) => {
            let mut child = base.clone();
            child.push(first.to_string());
            if !modules.contains_key(&child) {
                return None;
            }
        }
        None => return None,
    }
    // The module the path starts in, then the deepest module it names; an
    // item's name ends the walk, and a re-exported one is followed.
    let mut target = modules.get(&base).cloned();
    for seg in &segs[k..] {
        if seg.is_empty() {
            break;
        }
        base.push(seg.clone());
        match modules.get(&base) {
            Some(f) => target = Some(f.clone()),
            None => {
                base.pop();
                let via = target.as_ref().and_then(|f| re.get(f)).and_then(|names| names.get(seg));
                if let (Some(via), true) = (via, depth < 8) {
                    let from = modules.iter().find(|(_, f)| Some(*f) == target.as_ref()).map(|(m, _)| m.clone());
                    if let Some(found) = from.and_then(|m| resolve_at(via, &m, modules, re, depth + 1)) {
                        target = Some(found);
                    }
                }
                break;
            }
        }
    }
    target
}

/// The files a file takes names from: its `use` declarations, and the
/// `crate::a::b` and `super::c` paths in its code. A re-export (`pub use`)
/// or a module declaration names a child, not a dependency, and is left out.
fn imports(file: &str, text: &str, modules: &BTreeMap<Vec<String>, String>, re: &Reexports) -> BTreeSet<String> {
    let here = module_of(file);
    // A file's unit tests sit in an inner module at its end: not its layering.
    let text = text.split("#[cfg(test)]\nmod tests").next().unwrap_or(text);
    let code = code_only(text);
    let mut paths = Vec::new();
    for stmt in code.split(';') {
        let mut t = stmt.trim_start();
        // Attributes (`#[cfg(...)]`) and braces closing a block before it.
        while t.starts_with("#[") || t.starts_with('}') {
            t = t.split_once('\n').map_or("", |(_, rest)| rest).trim_start();
        }
        if let Some(tree) = t.strip_prefix("use ") {
            paths.extend(expand_use(tree));
        }
    }
    // Paths in expressions and types.
    for head in ["crate::", "super::"] {
        for (k, _) in code.match_indices(head) {
            let before = code[..k].chars().last().unwrap_or(' ');
            if before.is_alphanumeric() || before == '_' || before == ':' {
                continue;
            }
            let line_start = code[..k].rfind('\n').map_or(0, |n| n + 1);
            let line = code[line_start..].trim_start();
            if line.starts_with("pub use") || line.starts_with("pub(crate) use") {
                continue;
            }
            let path: String =
                code[k..].chars().take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':').collect();
            paths.push(path);
        }
    }
    paths.iter().filter_map(|p| resolve(p, &here, modules, re)).filter(|f| f != file).collect()
}

/// The strongly connected components with more than one file (Tarjan).
fn circles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct T<'a> {
        g: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a str) {
        let n = t.index.len();
        t.index.insert(v, n);
        t.low.insert(v, n);
        t.stack.push(v);
        t.on.insert(v);
        for w in t.g.get(v).into_iter().flatten() {
            let w = w.as_str();
            if !t.index.contains_key(w) {
                visit(t, w);
                let lw = t.low[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if t.on.contains(w) {
                let iw = t.index[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if t.low[v] == t.index[v] {
            let mut c = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on.remove(w);
                c.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if c.len() > 1 {
                c.sort();
                t.out.push(c);
            }
        }
    }
    let mut t = T {
        g: graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in graph.keys() {
        if !t.index.contains_key(v.as_str()) {
            visit(&mut t, v);
        }
    }
    t.out
}

/// The import map of `src/` (the library's files; `main.rs` and `cli/` are the
/// binary's and sit on top).
fn import_map() -> BTreeMap<String, BTreeSet<String>> {
    let files = all_sources();
    let lib: Vec<&(String, String)> = files.iter().filter(|(f, _)| f != "main.rs" && !f.starts_with("cli/")).collect();
    let modules: BTreeMap<Vec<String>, String> = lib.iter().map(|(f, _)| (module_of(f), f.clone())).collect();
    let re: Reexports = lib.iter().map(|(f, text)| (f.clone(), reexports_of(text))).collect();
    lib.iter().map(|(f, text)| (f.clone(), imports(f, text, &modules, &re))).collect()
}

#[test]
fn no_module_imports_one_that_imports_it_back() {
    let map = import_map();
    assert!(map.len() > 40, "the map read {} files", map.len());
    // The map sees real imports: the session reads the engine, a panel the session.
    assert!(map["app/session/mod.rs"].contains("calibration/mod.rs"), "{:?}", map["app/session/mod.rs"]);
    assert!(map["app/parameter_table.rs"].contains("app/session/mod.rs"));
    let found = circles(&map);
    if std::env::var_os("FINGERCAL_PRINT_IMPORTS").is_some() {
        for (f, deps) in &map {
            println!("{f} -> {}", deps.iter().cloned().collect::<Vec<_>>().join(", "));
        }
    }
    assert!(found.is_empty(), "import circles: {found:?}");
}

#[test]
fn the_engine_imports_no_view_and_the_session_no_panel() {
    let map = import_map();
    for (file, deps) in &map {
        let engine = !(file.starts_with("app/") || file.starts_with("render/") || file == "web.rs");
        if engine {
            let bad: Vec<_> = deps.iter().filter(|d| d.starts_with("app/") || d.starts_with("render/")).collect();
            assert!(bad.is_empty(), "the engine file {file} imports {bad:?}");
        }
        if file.starts_with("render/") {
            let bad: Vec<_> = deps.iter().filter(|d| d.starts_with("app/") || d.starts_with("calibration/")).collect();
            assert!(bad.is_empty(), "the renderer's {file} imports {bad:?}");
        }
        if file.starts_with("app/session/") {
            let allowed = |d: &str| d.starts_with("app/session/") || d == "app/layout.rs" || d == "app/platform.rs";
            let bad: Vec<_> = deps.iter().filter(|d| d.starts_with("app/") && !allowed(d)).collect();
            assert!(bad.is_empty(), "the session's {file} imports the views {bad:?}");
            assert!(!text_of(file).contains("egui_plot"), "{file} uses egui_plot");
            let teaching: Vec<_> = deps.iter().filter(|d| d.starts_with("app/teaching/")).collect();
            assert!(teaching.is_empty(), "the session's {file} imports the teaching wing {teaching:?}");
        }
    }
}

fn text_of(file: &str) -> String {
    std::fs::read_to_string(root().join("src").join(file)).unwrap()
}

/// `(file, line, name, length)` of every function longer than `MAX_FN_LINES`
/// without a comment saying why.
fn long_functions(file: &str, text: &str) -> Vec<(String, usize, String, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        let t = l.trim_start();
        let indent = &l[..l.len() - t.len()];
        let head = t
            .trim_start_matches("pub(crate) ")
            .trim_start_matches("pub(super) ")
            .trim_start_matches("pub ")
            .trim_start_matches("const ")
            .trim_start_matches("unsafe ");
        let Some(name) = head.strip_prefix("fn ") else { continue };
        let name: String = name.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
        // A declaration without a body (a trait's) or a one-line body.
        if l.trim_end().ends_with(';') || l.trim_end().ends_with('}') {
            continue;
        }
        let close = format!("{indent}}}");
        let Some(end) = (i + 1..lines.len()).find(|&j| lines[j] == close) else { continue };
        let n = end - i + 1;
        let why = lines[i.saturating_sub(3)..=i].iter().any(|l| l.contains(LONG_WHY));
        if n > MAX_FN_LINES && !why {
            out.push((file.to_string(), i + 1, name, n));
        }
    }
    out
}

#[test]
fn no_file_over_600_lines_and_no_function_over_80() {
    let mut files = all_sources();
    let xtask = root().join("xtask/src/main.rs");
    files.push(("../xtask/src/main.rs".into(), std::fs::read_to_string(xtask).unwrap()));
    let long_files: Vec<(String, usize)> = files
        .iter()
        .map(|(f, t)| (f.clone(), t.lines().count()))
        .filter(|(f, n)| *n > MAX_FILE_LINES && !head_of(&files, f).contains(LONG_WHY))
        .collect();
    assert!(long_files.is_empty(), "files over {MAX_FILE_LINES} lines: {long_files:?}");
    let long: Vec<_> = files.iter().flat_map(|(f, t)| long_functions(f, t)).collect();
    assert!(long.is_empty(), "functions over {MAX_FN_LINES} lines without a `{LONG_WHY}` comment: {long:?}");
    // The checker finds what it is meant to.
    let sample = format!("fn short() {{\n}}\n\nfn long() {{\n{}}}\n", "    x();\n".repeat(90));
    assert_eq!(long_functions("sample.rs", &sample).len(), 1);
}

/// A file's first five lines, where a `long:` comment would say why it is long.
fn head_of(files: &[(String, String)], name: &str) -> String {
    files
        .iter()
        .find(|(f, _)| f == name)
        .map_or(String::new(), |(_, t)| t.lines().take(5).collect::<Vec<_>>().join("\n"))
}

#[test]
fn every_design_section_a_comment_cites_exists() {
    let design = std::fs::read_to_string(root().join("docs/DESIGN.md")).unwrap();
    let sections: BTreeSet<String> = design
        .lines()
        .filter_map(|l| l.strip_prefix("## ").or_else(|| l.strip_prefix("### ")))
        .filter_map(|h| h.split_whitespace().next())
        .map(|n| n.trim_end_matches('.').to_string())
        .collect();
    let mut cited = 0;
    for (file, text) in all_sources() {
        for (k, _) in text.match_indices("DESIGN §") {
            let n: String =
                text[k + "DESIGN §".len()..].chars().take_while(|c| c.is_ascii_digit() || *c == '.').collect();
            let n = n.trim_end_matches('.');
            assert!(sections.contains(n), "{file} cites DESIGN §{n}, which docs/DESIGN.md does not have");
            cited += 1;
        }
    }
    assert!(cited >= 10, "only {cited} citations found");
}

#[test]
fn the_import_map_follows_re_exports_to_the_defining_file() {
    let map = import_map();
    // `use super::UrlState` in the teaching wing names session/link.rs, which
    // defines it, through session/mod.rs's `pub use link::{stem, UrlState}`.
    assert!(map["app/teaching/lesson.rs"].contains("app/session/link.rs"), "{:?}", map["app/teaching/lesson.rs"]);
    // A name defined in mod.rs itself stays there.
    assert!(map["app/teaching/mod.rs"].contains("app/session/mod.rs"));
    let re = reexports_of("pub use a::{B, c::D as E};\npub(crate) use f::G;\nuse h::I;");
    assert_eq!(re.keys().map(String::as_str).collect::<Vec<_>>(), ["B", "E", "G"]);
    assert_eq!(re["E"], "a::c::D");
}

#[test]
fn the_import_map_reads_use_trees_and_finds_circles() {
    assert_eq!(expand_use("a::{b, c::{d, e}}"), ["a::b", "a::c::d", "a::c::e"]);
    let g: BTreeMap<String, BTreeSet<String>> =
        [("a", vec!["b"]), ("b", vec!["c"]), ("c", vec!["a"]), ("d", vec!["a"])]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.into_iter().map(str::to_string).collect()))
            .collect();
    assert_eq!(circles(&g), vec![vec!["a".to_string(), "b".into(), "c".into()]]);
    let map = import_map();
    // A sibling's item, a parent's item and an inline path are all seen.
    assert!(map["app/session/apply_link.rs"].contains("app/session/mod.rs"));
    assert!(map["app/finger_scene.rs"].contains("app/finger_view.rs"));
    assert!(map["app/session/montecarlo.rs"].contains("app/platform.rs"));
}

/// Every file of `src/` is named in ARCHITECTURE.md, by its path from `src/`
/// in backticks (`app/teaching/mod.rs`), so that the map of rooms stays whole.
#[test]
fn architecture_md_names_every_file_of_src() {
    let arch = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let missing: Vec<String> =
        all_sources().into_iter().map(|(f, _)| f).filter(|f| !arch.contains(&format!("`{f}`"))).collect();
    assert!(missing.is_empty(), "ARCHITECTURE.md does not name {missing:?}");
    // The check sees a missing name.
    assert!(!arch.contains("`app/no_such_file.rs`"));
}

/// DESIGN.md §4.5 lists every field the report JSON writes, top-level and
/// per parameter: read off a real report, not off a list kept by hand.
#[test]
fn design_md_lists_every_report_field() {
    let design = std::fs::read_to_string(root().join("docs/DESIGN.md")).unwrap();
    let section = design.split("### 4.5 Report JSON").nth(1).and_then(|s| s.split("\n### ").next()).unwrap();
    let model = fingercal::kinematics::Model::index_finger();
    let sample = &fingercal::samples::SAMPLES[0];
    let trial = fingercal::Trial::from_bytes(sample.text.as_bytes(), sample.file, &model).unwrap();
    let mut cal = fingercal::calibration::Calibration::new(model, trial, Default::default()).unwrap();
    cal.solve();
    let mut report = fingercal::io::Report::new(&cal);
    report.timing = fingercal::io::Timing::of(vec![0.001, 0.002]);
    let json: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
    let top: Vec<String> = json.as_object().unwrap().keys().cloned().collect();
    let per_parameter: Vec<String> = json["parameters"]["d2"].as_object().unwrap().keys().cloned().collect();
    assert!(top.len() >= 37, "{} fields: {top:?}", top.len());
    let missing: Vec<&String> =
        top.iter().chain(&per_parameter).filter(|k| !section.contains(&format!("`{k}`"))).collect();
    assert!(missing.is_empty(), "DESIGN.md §4.5 misses the report fields {missing:?}");
}

/// `AppState` is what a session is (at most 20 fields), each `impl AppState`
/// block sits in a file of its own named for what it does, and the teaching
/// wing adds none: it works on a session, it does not grow one.
#[test]
fn app_state_is_a_session_and_no_more() {
    let text = text_of("app/session/mod.rs");
    let body = text.split("pub struct AppState {").nth(1).and_then(|b| b.split("\n}\n").next()).unwrap();
    let fields: Vec<&str> =
        body.lines().map(str::trim).filter(|l| !l.starts_with("//") && l.ends_with(',') && l.contains(':')).collect();
    assert!((10..=20).contains(&fields.len()), "AppState has {} fields: {fields:?}", fields.len());
    for (file, text) in all_sources() {
        let blocks = text.matches("impl AppState {").count();
        assert!(blocks <= 1, "{file} has {blocks} impl AppState blocks");
        if file.starts_with("app/teaching/") {
            assert_eq!(blocks, 0, "the teaching wing's {file} adds methods to AppState");
        }
    }
}
