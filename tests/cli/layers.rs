//! The layering of `src/`, read from its `crate::` paths (use statements and inline paths), as
//! `docs/architecture.md` states it: `model` imports nothing else of the crate, `kernel` only
//! `model`, `sampling` and `stats` know no study, kernel, fit or IO, and no two top-level modules
//! import each other, directly or round a longer loop. Leaf modules (those importing no other
//! module) may be used by every layer. A module is the first path component under `src/`
//! (`src/model/gear.rs` is `model`, `src/limits.rs` is `limits`); comments and what follows a
//! file's first `#[cfg(test)]` are not read. Within a folder, no two files may import each other.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Graph = BTreeMap<String, BTreeSet<String>>;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("list src") {
        let p = e.expect("entry").path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The file's code: comments dropped, unit tests cut off.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).expect("read source");
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines().map(|l| l.find("//").map_or(l, |i| &l[..i])).collect::<Vec<_>>().join("\n")
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths that follow `prefix` (`crate::`, `super::`) in `text`, each as its segments up to
/// the first that is not a lower-case name; a `{...}` group yields one path per member.
fn paths_after(text: &str, prefix: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for (i, _) in text.match_indices(prefix) {
        if text[..i].chars().next_back().is_some_and(is_ident) {
            continue;
        }
        out.extend(paths_at(&text[i + prefix.len()..]));
    }
    out
}

fn paths_at(rest: &str) -> Vec<Vec<String>> {
    if let Some(group) = rest.strip_prefix('{') {
        let (mut depth, mut start, mut members) = (0, 0, Vec::new());
        for (j, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    members.push(&group[start..j]);
                    break;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    members.push(&group[start..j]);
                    start = j + 1;
                }
                _ => {}
            }
        }
        return members.into_iter().flat_map(|m| paths_at(m.trim_start())).collect();
    }
    let mut segs = Vec::new();
    let mut s = rest;
    loop {
        let end = s.find(|c: char| !is_ident(c)).unwrap_or(s.len());
        let name = &s[..end];
        if name.is_empty() || !name.starts_with(|c: char| c.is_ascii_lowercase() || c == '_') {
            break;
        }
        segs.push(name.to_string());
        match s[end..].strip_prefix("::") {
            Some(next) if next.starts_with('{') => {
                // The group's members under this prefix, and the prefix itself (the members may all
                // be items: `crate::model::{Kind, Lane}` still imports `model`).
                let mut out: Vec<Vec<String>> =
                    paths_at(next).into_iter().map(|p| [segs.clone(), p].concat()).collect();
                out.push(segs);
                return out;
            }
            Some(next) => s = next,
            None => break,
        }
    }
    if segs.is_empty() {
        vec![]
    } else {
        vec![segs]
    }
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Top-level module of a file under `src/`, or `None` for the crate roots.
fn module_of(rel: &Path) -> Option<String> {
    let first = rel.components().next()?.as_os_str().to_str()?.to_string();
    let name = first.strip_suffix(".rs").unwrap_or(&first).to_string();
    (name != "lib" && name != "main").then_some(name)
}

fn graph() -> Graph {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut g = Graph::new();
    for f in files {
        let Some(module) = module_of(f.strip_prefix(src()).expect("under src")) else { continue };
        let deps: BTreeSet<String> =
            paths_after(&code(&f), "crate::").into_iter().map(|p| p[0].clone()).filter(|d| *d != module).collect();
        g.entry(module).or_default().extend(deps);
    }
    let known: BTreeSet<String> = g.keys().cloned().collect();
    for deps in g.values_mut() {
        deps.retain(|d| known.contains(d));
    }
    g
}

fn leaves(g: &Graph) -> BTreeSet<String> {
    g.iter().filter(|(_, d)| d.is_empty()).map(|(m, _)| m.clone()).collect()
}

/// Every module reachable from `from`.
fn reach(g: &Graph, from: &str) -> BTreeSet<String> {
    let (mut seen, mut todo) = (BTreeSet::new(), vec![from.to_string()]);
    while let Some(m) = todo.pop() {
        for d in g.get(&m).into_iter().flatten() {
            if seen.insert(d.clone()) {
                todo.push(d.clone());
            }
        }
    }
    seen
}

#[test]
fn the_layers_hold() {
    let g = graph();
    for m in ["model", "kernel", "study", "analysis", "sampling", "stats", "io"] {
        assert!(g.contains_key(m), "no module `{m}` under src/: {:?}", g.keys());
    }
    // The reading itself: edges known to exist are found.
    assert!(g["kernel"].contains("model") && g["analysis"].contains("kernel"), "graph misread: {g:?}");
    let leaves = leaves(&g);
    let mut bad = Vec::new();
    let mut only = |m: &str, allowed: &[&str]| {
        let extra: Vec<&String> =
            g[m].iter().filter(|d| !allowed.contains(&d.as_str()) && !leaves.contains(*d)).collect();
        if !extra.is_empty() {
            bad.push(format!("{m} imports {extra:?}"));
        }
    };
    only("model", &[]);
    only("kernel", &["model"]);
    for m in ["sampling", "stats"] {
        let hit: Vec<&String> =
            g[m].iter().filter(|d| ["study", "kernel", "io", "fit"].contains(&d.as_str())).collect();
        if !hit.is_empty() {
            bad.push(format!("{m} imports {hit:?}"));
        }
    }
    for m in g.keys() {
        if reach(&g, m).contains(m) {
            bad.push(format!("{m} imports itself round a loop: {:?}", g[m]));
        }
    }
    assert!(bad.is_empty(), "layering: {}", bad.join("; "));
}

/// The files of one folder under `src/` that each file imports: `super::NAME` from a file in a
/// folder, `self::NAME` from a `mod.rs`, and `crate::FOLDER::NAME` paths into its own folder.
#[test]
fn no_two_files_import_each_other() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    // file (path under src/, without .rs, `mod` for a folder's mod.rs) -> sibling files it names
    let mut edges: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::new();
    for f in &files {
        let rel = f.strip_prefix(src()).expect("under src").with_extension("");
        let folder = rel.parent().unwrap_or(Path::new("")).to_path_buf();
        let is_mod = rel.file_name().is_some_and(|n| n == "mod");
        let text = code(f);
        let mut named: Vec<String> = Vec::new();
        if !is_mod {
            named.extend(paths_after(&text, "super::").into_iter().map(|p| p[0].clone()));
        }
        let crate_folder: Vec<String> = folder.iter().map(|c| c.to_string_lossy().into_owned()).collect();
        for p in paths_after(&text, "crate::") {
            if p.len() > crate_folder.len() && p[..crate_folder.len()] == crate_folder[..] {
                named.push(p[crate_folder.len()].clone());
            }
        }
        let me = rel.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        for n in named {
            let sibling = folder.join(&n);
            let exists = src().join(&sibling).with_extension("rs").is_file() || src().join(&sibling).is_dir();
            if n != me && exists {
                edges.entry(rel.clone()).or_default().insert(sibling);
            }
        }
    }
    let mut pairs = Vec::new();
    for (a, bs) in &edges {
        for b in bs {
            // A folder `b/` is imported as `b`; its files live under b/.
            let back = edges.get(b).or_else(|| edges.get(&b.join("mod")));
            if a < b && back.is_some_and(|s| s.contains(a)) {
                pairs.push(format!("{} <-> {}", a.display(), b.display()));
            }
        }
    }
    assert!(pairs.is_empty(), "files importing each other: {pairs:?}");
}

/// The backticked names of a Markdown table cell.
fn ticked(cell: &str) -> Vec<String> {
    cell.split('`').skip(1).step_by(2).map(str::to_string).collect()
}

#[test]
fn the_architecture_table_is_the_tree() {
    let g = graph();
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/architecture.md"))
        .expect("docs/architecture.md");
    let mut listed = BTreeSet::new();
    let mut bad = Vec::new();
    for row in doc.lines().filter(|l| l.starts_with("| `src/")) {
        let cells: Vec<&str> = row.split('|').collect();
        let (paths, imports) = (ticked(cells[1]), ticked(cells[3]));
        let mut modules = BTreeSet::new();
        for p in &paths {
            let rel = p.strip_prefix("src/").expect("a path under src/");
            if !Path::new(env!("CARGO_MANIFEST_DIR")).join(p).exists() {
                bad.push(format!("`{p}` does not exist"));
            }
            modules.extend(module_of(Path::new(rel.trim_end_matches('/'))));
        }
        let actual: BTreeSet<String> = modules
            .iter()
            .flat_map(|m| g.get(m).cloned().unwrap_or_default())
            .filter(|d| !modules.contains(d))
            .collect();
        let written: BTreeSet<String> = imports.into_iter().collect();
        if actual != written {
            bad.push(format!("{paths:?} import {actual:?}, the table says {written:?}"));
        }
        listed.extend(modules);
    }
    let missing: Vec<&String> = g.keys().filter(|m| !listed.contains(*m)).collect();
    if !missing.is_empty() {
        bad.push(format!("modules without a row: {missing:?}"));
    }
    assert!(bad.is_empty(), "docs/architecture.md: {}", bad.join("; "));
}

/// `kernel/` reaches every element and coupling through their interfaces (issue 29): no path
/// into a kind's file (`crate::model::friction`, `crate::model::coupling::aar`) and no variant of
/// either kind enum (`Kind::Friction`, `CouplingKind::Cushioning`) in its code.
#[test]
fn the_kernel_names_no_element_or_coupling_kind() {
    use railimpact::model::coupling::CouplingKind;
    use railimpact::model::Kind;
    let element_files: Vec<String> = Kind::ALL.iter().map(|k| k.name().to_string()).collect();
    // Each kind's file is named as its `kind = "..."` (checked: the file exists).
    let coupling_files: Vec<&str> = CouplingKind::ALL.iter().map(|k| k.name()).collect();
    for f in &coupling_files {
        assert!(src().join(format!("model/coupling/{f}.rs")).is_file(), "no file for coupling kind {f}");
    }
    let variants: Vec<String> = Kind::ALL
        .iter()
        .map(|k| format!("Kind::{k:?}"))
        .chain(CouplingKind::ALL.iter().map(|k| format!("CouplingKind::{k:?}")))
        .collect();
    let mut files = Vec::new();
    rust_files(&src().join("kernel"), &mut files);
    assert!(files.len() > 5, "kernel files: {files:?}");
    let mut named = Vec::new();
    for f in &files {
        let text = code(f);
        for p in paths_after(&text, "crate::model::") {
            let hit = match p.as_slice() {
                [file, ..] if element_files.contains(file) => true,
                [c, file, ..] if c == "coupling" && coupling_files.contains(&file.as_str()) => true,
                _ => false,
            };
            if hit {
                named.push(format!("{}: crate::model::{}", f.display(), p.join("::")));
            }
        }
        for v in &variants {
            if text.contains(v.as_str()) {
                named.push(format!("{}: {v}", f.display()));
            }
        }
    }
    assert!(named.is_empty(), "the kernel names kinds: {named:?}");
}
