//! The house's rules, kept by a test over the workspace's sources (issue 26):
//! - no import circles: no two modules import each other, directly or through others, where
//!   a `use` of an item re-exported by a module counts as a use of the module that defines it;
//! - no source file over 700 lines of code (blank lines, comments and unit tests below the
//!   first `#[cfg(test)]` not counted);
//! - no `too_many_arguments` allowance.
//!
//! Modules are files (`lib.rs`/`main.rs`, `a.rs`, `a/mod.rs`); inline modules other than
//! unit tests are not used in product code here.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};

const MAX_CODE_LINES: usize = 700;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// One crate's modules: path (`crate::a::b` as ["a", "b"]) -> its product source.
fn crate_modules(src: &Path) -> BTreeMap<Vec<String>, String> {
    let mut out = BTreeMap::new();
    let root = if src.join("lib.rs").exists() { src.join("lib.rs") } else { src.join("main.rs") };
    walk(&root, Vec::new(), &mut out);
    out
}

fn walk(file: &Path, module: Vec<String>, out: &mut BTreeMap<Vec<String>, String>) {
    let text = std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let product = product_part(&text);
    let dir = match file.file_name().and_then(|n| n.to_str()) {
        Some("lib.rs" | "main.rs" | "mod.rs") => file.parent().unwrap().to_path_buf(),
        _ => file.with_extension(""),
    };
    for child in child_modules(&product) {
        let (flat, nested) = (dir.join(format!("{child}.rs")), dir.join(&child).join("mod.rs"));
        let path = if flat.exists() { flat } else { nested };
        if path.exists() {
            let mut m = module.clone();
            m.push(child);
            walk(&path, m, out);
        }
    }
    out.insert(module, product);
}

/// The file up to its first `#[cfg(test)]`, comments removed.
fn product_part(text: &str) -> String {
    let cut = text.find("#[cfg(test)]").unwrap_or(text.len());
    let mut out = String::new();
    let mut in_block = false;
    for line in text[..cut].lines() {
        let mut l = line;
        if in_block {
            match l.find("*/") {
                Some(i) => {
                    l = &l[i + 2..];
                    in_block = false;
                }
                None => continue,
            }
        }
        if let Some(i) = l.find("/*") {
            in_block = !l[i..].contains("*/");
            l = &l[..i];
        }
        let l = match l.trim_start().starts_with("//") {
            true => "",
            false => l,
        };
        out.push_str(l);
        out.push('\n');
    }
    out
}

/// `mod name;` declarations (not inline `mod name { .. }` blocks).
fn child_modules(src: &str) -> Vec<String> {
    src.lines()
        .filter_map(|l| {
            let l = l.trim();
            let rest = l.strip_prefix("pub ").or_else(|| l.strip_prefix("pub(crate) ")).unwrap_or(l);
            let name = rest.strip_prefix("mod ")?.strip_suffix(';')?;
            Some(name.trim().to_string())
        })
        .collect()
}

/// Every `use` statement's paths, expanded (`a::{b, c::d}` -> `a::b`, `a::c::d`), with whether
/// the statement is a `pub use` (a re-export).
fn use_paths(src: &str) -> Vec<(bool, Vec<String>)> {
    let mut out = Vec::new();
    let mut rest = src;
    while let Some(i) = find_use(rest) {
        let (public, start) = i;
        let stmt_end = rest[start..].find(';').map(|e| start + e).unwrap_or(rest.len());
        let tree = rest[start..stmt_end].split_whitespace().collect::<Vec<_>>().join(" ");
        for p in expand(&tree) {
            out.push((public, p));
        }
        rest = &rest[stmt_end..];
    }
    out
}

/// The next `use` statement: (is `pub`, where its tree starts).
fn find_use(src: &str) -> Option<(bool, usize)> {
    let mut offset = 0;
    for line in src.split_inclusive('\n') {
        let t = line.trim_start();
        let indent = line.len() - t.len();
        for (prefix, public) in [("use ", false), ("pub use ", true), ("pub(crate) use ", true), ("pub(super) use ", true)] {
            if t.starts_with(prefix) {
                return Some((public, offset + indent + prefix.len()));
            }
        }
        offset += line.len();
    }
    None
}

fn expand(tree: &str) -> Vec<Vec<String>> {
    let segments = |path: &str| -> Vec<String> { path.split("::").map(str::trim).filter(|s| !s.is_empty()).map(str::to_string).collect() };
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        return vec![segments(tree.split(" as ").next().unwrap_or(tree))];
    };
    let prefix = segments(&tree[..open]);
    let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
    let mut parts = Vec::new();
    let (mut depth, mut from) = (0, 0);
    for (i, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[from..i]);
                from = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[from..]);
    parts
        .into_iter()
        .filter(|p| !p.trim().is_empty())
        .flat_map(|p| {
            expand(p).into_iter().map(|tail| {
                let mut full = prefix.clone();
                full.extend(tail.into_iter().filter(|s| s != "self"));
                full
            })
        })
        .collect()
}

/// The public items a module defines (`pub struct Name`, `pub fn name`, ...).
fn defined_names(src: &str) -> BTreeSet<String> {
    let kinds = ["struct", "enum", "fn", "type", "const", "static", "trait", "union", "mod"];
    let mut out = BTreeSet::new();
    for line in src.lines() {
        let Some(rest) = line.trim_start().strip_prefix("pub ") else { continue };
        let mut words = rest.split(|c: char| !(c.is_alphanumeric() || c == '_')).filter(|w| !w.is_empty());
        if let (Some(kind), Some(name)) = (words.next(), words.next()) {
            if kinds.contains(&kind) {
                out.insert(name.to_string());
            }
        }
    }
    out
}

/// A crate's module graph: module -> modules it imports (re-exports followed to the module
/// that defines the item).
fn import_graph(modules: &BTreeMap<Vec<String>, String>) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    // Each module's uses, made absolute (`crate::...` as a module path plus a tail).
    let absolute = |module: &Vec<String>, path: &[String]| -> Option<Vec<String>> {
        let mut base: Vec<String>;
        let mut rest = path;
        match path.first().map(String::as_str) {
            Some("crate") => {
                base = Vec::new();
                rest = &path[1..];
            }
            Some("self") => {
                base = module.clone();
                rest = &path[1..];
            }
            Some("super") => {
                base = module.clone();
                while rest.first().map(String::as_str) == Some("super") {
                    base.pop();
                    rest = &rest[1..];
                }
            }
            Some(first) => {
                // A child module of this one, or another crate.
                let mut child = module.clone();
                child.push(first.to_string());
                if !modules.contains_key(&child) {
                    return None;
                }
                base = module.clone();
            }
            None => return None,
        }
        base.extend(rest.iter().cloned());
        Some(base)
    };
    // The longest module prefix of an absolute path, and the item name after it.
    let split = |path: &[String]| -> (Vec<String>, Option<String>) {
        for n in (0..=path.len()).rev() {
            if modules.contains_key(&path[..n].to_vec()) {
                return (path[..n].to_vec(), path.get(n).cloned());
            }
        }
        (Vec::new(), path.first().cloned())
    };
    let mut exports: HashMap<(Vec<String>, String), Vec<String>> = HashMap::new();
    let mut globs: HashMap<Vec<String>, Vec<Vec<String>>> = HashMap::new();
    let mut uses: BTreeMap<Vec<String>, Vec<Vec<String>>> = BTreeMap::new();
    for (m, src) in modules {
        for (public, p) in use_paths(src) {
            let Some(abs) = absolute(m, &p) else { continue };
            match abs.last().map(String::as_str) {
                // `pub use m::*`: the names m defines are this module's too.
                Some("*") if public => globs.entry(m.clone()).or_default().push(abs[..abs.len() - 1].to_vec()),
                Some(name) if public => {
                    exports.insert((m.clone(), name.to_string()), abs.clone());
                }
                _ => {}
            }
            uses.entry(m.clone()).or_default().push(abs);
        }
    }
    // Names each module defines, for the glob re-exports.
    let defined: HashMap<&Vec<String>, BTreeSet<String>> = modules.iter().map(|(m, src)| (m, defined_names(src))).collect();
    for (m, targets) in &globs {
        for t in targets {
            for name in defined.get(t).into_iter().flatten() {
                let mut item = t.clone();
                item.push(name.clone());
                exports.entry((m.clone(), name.clone())).or_insert(item);
            }
        }
    }
    // Follows re-exports to the module that defines an item (bounded against loops).
    let resolve = |abs: &Vec<String>| -> Vec<String> {
        let mut path = abs.clone();
        for _ in 0..16 {
            let (module, item) = split(&path);
            match item.and_then(|i| exports.get(&(module.clone(), i))) {
                Some(next) if *next != path => path = next.clone(),
                _ => return module,
            }
        }
        split(&path).0
    };
    let mut graph: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = modules.keys().map(|m| (m.clone(), BTreeSet::new())).collect();
    for (m, list) in uses {
        for abs in list {
            let target = resolve(&abs);
            if target != m {
                graph.get_mut(&m).unwrap().insert(target);
            }
        }
    }
    graph
}

/// Strongly connected components of more than one module (Tarjan's algorithm).
fn cycles(graph: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>) -> Vec<Vec<Vec<String>>> {
    struct State<'g> {
        graph: &'g BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        index: HashMap<&'g Vec<String>, usize>,
        low: HashMap<&'g Vec<String>, usize>,
        stack: Vec<&'g Vec<String>>,
        on_stack: BTreeSet<&'g Vec<String>>,
        out: Vec<Vec<Vec<String>>>,
    }
    fn visit<'g>(s: &mut State<'g>, v: &'g Vec<String>) {
        let i = s.index.len();
        s.index.insert(v, i);
        s.low.insert(v, i);
        s.stack.push(v);
        s.on_stack.insert(v);
        for w in s.graph.get(v).into_iter().flatten() {
            let Some((w, _)) = s.graph.get_key_value(w) else { continue };
            if !s.index.contains_key(w) {
                visit(s, w);
                let lw = s.low[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if s.on_stack.contains(w) {
                let iw = s.index[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if s.low[v] == s.index[v] {
            let mut component = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on_stack.remove(w);
                component.push(w.clone());
                if w == v {
                    break;
                }
            }
            if component.len() > 1 {
                s.out.push(component);
            }
        }
    }
    let mut s = State { graph, index: HashMap::new(), low: HashMap::new(), stack: Vec::new(), on_stack: BTreeSet::new(), out: Vec::new() };
    for v in graph.keys() {
        if !s.index.contains_key(v) {
            visit(&mut s, v);
        }
    }
    s.out
}

fn crates() -> Vec<(String, PathBuf)> {
    let mut out: Vec<(String, PathBuf)> = std::fs::read_dir(workspace().join("crates"))
        .unwrap()
        .filter_map(|e| {
            let dir = e.ok()?.path();
            let src = dir.join("src");
            src.is_dir().then(|| (dir.file_name().unwrap().to_string_lossy().into_owned(), src))
        })
        .collect();
    out.sort();
    out
}

fn name(m: &[String]) -> String {
    if m.is_empty() {
        "crate".into()
    } else {
        m.join("::")
    }
}

#[test]
fn no_module_imports_one_that_imports_it() {
    let mut found = Vec::new();
    for (krate, src) in crates() {
        let modules = crate_modules(&src);
        // A crate of one file (kiln-exposure, kiln-raybench) has no modules to tie in a circle.
        assert!(!modules.is_empty(), "{krate}: no modules found under {}", src.display());
        for c in cycles(&import_graph(&modules)) {
            found.push(format!("{krate}: {}", c.iter().map(|m| name(m)).collect::<Vec<_>>().join(" <-> ")));
        }
    }
    assert!(found.is_empty(), "import circles:\n{}", found.join("\n"));
}

#[test]
fn the_circle_finder_sees_a_circle_through_a_re_export() {
    // a uses b's item; b uses the root's re-export of a's item: a -> b -> a.
    let modules: BTreeMap<Vec<String>, String> = [
        (vec![], "mod a;\nmod b;\npub use a::Thing;\n".to_string()),
        (vec!["a".to_string()], "use super::b::Other;\npub struct Thing;\n".to_string()),
        (vec!["b".to_string()], "use crate::{Thing as Renamed};\npub struct Other;\n".to_string()),
    ]
    .into_iter()
    .collect();
    let found = cycles(&import_graph(&modules));
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].len(), 2);
}

/// Every product and test source file of the workspace's crates (their `src/` trees).
fn rust_files() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack: Vec<PathBuf> = crates().into_iter().map(|(_, src)| src).collect();
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn no_source_file_outgrew_itself() {
    let long: Vec<String> = rust_files()
        .into_iter()
        .filter(|p| p.file_name().is_some_and(|n| n != "tests.rs"))
        .filter_map(|p| {
            let code = product_part(&std::fs::read_to_string(&p).unwrap()).lines().filter(|l| !l.trim().is_empty()).count();
            (code > MAX_CODE_LINES).then(|| format!("{}: {code} lines of code", p.display()))
        })
        .collect();
    assert!(long.is_empty(), "over {MAX_CODE_LINES} lines of code:\n{}", long.join("\n"));
}

#[test]
fn no_function_is_allowed_too_many_arguments() {
    let allowed: Vec<String> = rust_files()
        .into_iter()
        .filter(|p| std::fs::read_to_string(p).unwrap().contains("too_many_arguments)]"))
        .map(|p| p.display().to_string())
        .collect();
    assert!(allowed.is_empty(), "too_many_arguments allowed in: {allowed:?}");
}
