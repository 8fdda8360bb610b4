//! The docs cannot drift from the code silently. This test fails when:
//! - a generated block of a page in `docs/` (the command line, the parameters, the metrics, the
//!   CSV's columns, the stop kinds) is not what the code generates now;
//! - a relative link in `README.md` or `docs/` points at no file, at a
//!   heading the file does not have, or out of the repository;
//! - a `contourlab ...` command line in their code blocks uses a subcommand or flag the binary
//!   does not have (each is parsed by the real command line: `contourlab docs
//!   check-commands`);
//! - a file of the repository cites a path outside it.
//!
//! After a change that is meant to change a generated block:
//!
//! ```sh
//! CONTOURLAB_BLESS=1 cargo test -p contourlab --test docs
//! ```

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the workspace")
        .to_path_buf()
}

fn contourlab(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_contourlab"))
        .args(args)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "contourlab {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8")
}

/// The pages the docs consist of: README and every page of `docs/`.
fn pages() -> Vec<PathBuf> {
    let root = root();
    let mut pages = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    pages.extend(docs);
    pages
}

/// The generated blocks: page, block name, the command whose output it is.
const GENERATED: &[(&str, &str, &[&str])] = &[
    ("docs/cli.md", "cli", &["docs", "cli"]),
    ("docs/parameters.md", "params", &["params"]),
    ("docs/metrics.md", "metrics", &["docs", "metrics"]),
    ("docs/recordings.md", "signals", &["docs", "signals"]),
    ("docs/recordings.md", "stop-kinds", &["docs", "stop-kinds"]),
];

#[test]
fn the_generated_blocks_are_what_the_code_generates() {
    let bless = std::env::var_os("CONTOURLAB_BLESS").is_some();
    let mut stale = Vec::new();
    for (page, name, args) in GENERATED {
        let path = root().join(page);
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{page}: {e}"));
        let start = format!("<!-- generated:{name}:start -->\n");
        let end = format!("<!-- generated:{name}:end -->");
        let (Some(a), Some(b)) = (text.find(&start), text.find(&end)) else {
            panic!("{page}: no `{start}` ... `{end}` block");
        };
        let now = contourlab(args);
        let block = &text[a + start.len()..b];
        if block != now {
            stale.push(format!("{page} ({name}: `contourlab {}`)", args.join(" ")));
            if bless {
                let new = format!("{}{now}{}", &text[..a + start.len()], &text[b..]);
                std::fs::write(&path, new).expect("write the page");
            }
        }
    }
    if bless {
        eprintln!("docs: regenerated {stale:?}");
        return;
    }
    assert!(
        stale.is_empty(),
        "generated blocks differ from the code (CONTOURLAB_BLESS=1 cargo test -p contourlab \
         --test docs regenerates them): {stale:?}"
    );
}

/// GitHub's anchor of a heading: lower case, spaces to `-`, punctuation other than `-` and
/// `_` dropped.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c.to_lowercase().next()?),
            _ => None,
        })
        .collect()
}

/// The anchors of a Markdown file's headings (outside code blocks).
fn anchors(text: &str) -> Vec<String> {
    let mut in_block = false;
    let mut out = Vec::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_block = !in_block;
        } else if !in_block && line.starts_with('#') {
            out.push(anchor(line.trim_start_matches('#')));
        }
    }
    out
}

/// The targets of the Markdown links and images of a text (outside code blocks and inline
/// code), with their line numbers.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut in_block = false;
    for (n, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            in_block = !in_block;
            continue;
        }
        if in_block {
            continue;
        }
        // Inline code is not a link.
        let mut plain = String::new();
        for (i, part) in line.split('`').enumerate() {
            if i % 2 == 0 {
                plain.push_str(part);
            }
        }
        let mut rest = plain.as_str();
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let Some(j) = after.find(')') else { break };
            out.push((n + 1, after[..j].trim().to_string()));
            rest = &after[j..];
        }
    }
    out
}

#[test]
fn every_relative_link_points_at_a_file_and_heading_in_the_repository() {
    let root = root().canonicalize().expect("the workspace");
    let mut broken = Vec::new();
    for page in pages() {
        let text = std::fs::read_to_string(&page).expect("a page");
        let name = page
            .strip_prefix(&root)
            .unwrap_or(&page)
            .display()
            .to_string();
        for (line, target) in links(&text) {
            if target.starts_with("http://")
                || target.starts_with("https://")
                || target.starts_with("mailto:")
            {
                continue;
            }
            let (file, fragment) = match target.split_once('#') {
                Some((f, a)) => (f, Some(a)),
                None => (target.as_str(), None),
            };
            let resolved = if file.is_empty() {
                page.clone()
            } else {
                page.parent().expect("a folder").join(file)
            };
            let Ok(resolved) = resolved.canonicalize() else {
                broken.push(format!("{name}:{line}: {target}: no such file"));
                continue;
            };
            if !resolved.starts_with(&root) {
                broken.push(format!("{name}:{line}: {target}: outside the repository"));
                continue;
            }
            if let Some(a) = fragment
                && resolved.extension().is_some_and(|e| e == "md")
            {
                let linked = std::fs::read_to_string(&resolved).expect("the linked page");
                if !anchors(&linked).iter().any(|h| h == a) {
                    broken.push(format!("{name}:{line}: {target}: no such heading"));
                }
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn every_command_line_in_the_docs_is_the_binarys() {
    let pages: Vec<String> = pages().iter().map(|p| p.display().to_string()).collect();
    let mut args = vec!["docs", "check-commands"];
    args.extend(pages.iter().map(String::as_str));
    let out = contourlab(&args);
    let n: usize = out
        .split_whitespace()
        .next()
        .and_then(|w| w.parse().ok())
        .expect("a count");
    assert!(n >= 20, "only {n} command lines found: {out}");
}

/// Text files of the repository (not build output, not fetched packages).
fn repository_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("a folder").flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            if !matches!(name.as_str(), "target" | ".git" | "node_modules") {
                repository_files(&p, out);
            }
        } else if p.extension().is_some_and(|x| {
            [
                "rs", "md", "toml", "py", "sh", "mjs", "json", "txt", "svg", "xml",
            ]
            .contains(&x.to_string_lossy().as_ref())
        }) || p
            .parent()
            .and_then(Path::file_name)
            .is_some_and(|d| d == ".ci")
        {
            out.push(p);
        }
    }
}

#[test]
fn no_file_cites_a_path_outside_the_repository() {
    let root = root();
    let mut files = Vec::new();
    repository_files(&root, &mut files);
    // Spelled in pieces, so that this file does not cite them itself.
    let outside = [
        ["..", "/shared"].concat(),
        ["shared", "/thesis"].concat(),
        ["NOTES", ".md"].concat(),
        ["/work", "/"].concat(),
    ];
    let mut cited = Vec::new();
    for f in &files {
        let Ok(text) = std::fs::read_to_string(f) else {
            continue;
        };
        for (n, line) in text.lines().enumerate() {
            if let Some(o) = outside.iter().find(|o| line.contains(o.as_str())) {
                cited.push(format!(
                    "{}:{}: {o}",
                    f.strip_prefix(&root).unwrap_or(f).display(),
                    n + 1
                ));
            }
        }
    }
    assert!(
        cited.is_empty(),
        "files cite paths outside the repository:\n{}",
        cited.join("\n")
    );
}
