//! The shape of the library's source, held to what docs/api.md promises: no function in `src/`
//! longer than 120 lines, and at most 300 public item lines (`pub fn`, `pub struct`, … written
//! `pub` without a restriction) in `src/`.
//!
//! The scan is lexical and independent of the compiler: comments, string and character literals
//! are blanked (so braces inside them do not count), then every `fn` with a body is measured from
//! the line of its `fn` keyword to the line of its closing brace.

use std::fs;
use std::path::{Path, PathBuf};

/// The longest a function in `src/` may be, in lines (its `fn` line to its closing brace).
const MAX_FUNCTION_LINES: usize = 120;
/// The most public item lines `src/` may have.
const MAX_PUBLIC_ITEMS: usize = 300;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// `text` with comments, string literals and character literals replaced by spaces (newlines
/// kept, so line numbers stay).
fn blank(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let keep = |ch: char| if ch == '\n' { '\n' } else { ' ' };
    while i < c.len() {
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            loop {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(keep(c[i]));
                    i += 1;
                }
            }
        } else if c[i] == 'r'
            && (c.get(i + 1) == Some(&'"') || c.get(i + 1) == Some(&'#'))
            && (i == 0 || !(c[i - 1].is_alphanumeric() || c[i - 1] == '_'))
        {
            // A raw string r"…" or r#"…"#.
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if c[j] == '"' && (0..hashes).all(|h| c.get(j + 1 + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            for &ch in &c[i..j] {
                out.push(keep(ch));
            }
            i = j;
        } else if c[i] == '"' {
            out.push(' ');
            i += 1;
            while c[i] != '"' {
                if c[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                out.push(keep(c[i]));
                i += 1;
            }
            out.push(' ');
            i += 1;
        } else if c[i] == '\'' {
            // A character literal ('{', '\n', '\u{7b}') or a lifetime ('a).
            let close = if c.get(i + 1) == Some(&'\\') {
                (i + 2..c.len().min(i + 12)).find(|&j| c[j] == '\'')
            } else if c.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match close {
                Some(j) => {
                    for _ in i..=j {
                        out.push(' ');
                    }
                    i = j + 1;
                }
                None => {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// Whether `word` occurs in `line` as a whole word.
fn has_word(line: &str, word: &str) -> bool {
    line.split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .any(|w| w == word)
}

/// (file:line name, lines) of every function with a body.
fn function_lengths(path: &Path) -> Vec<(String, usize)> {
    let code = blank(&fs::read_to_string(path).unwrap());
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    for (n, line) in lines.iter().enumerate() {
        if !has_word(line, "fn") {
            continue;
        }
        let after = line.split("fn").nth(1).unwrap_or("").trim_start();
        let name: String = after
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if name.is_empty() {
            continue; // a `fn(…)` type
        }
        // The body's opening brace: the first `{` before any `;` at bracket depth 0.
        let mut depth = 0i64;
        let mut open = None;
        'scan: for (m, l) in lines.iter().enumerate().skip(n) {
            let start = if m == n { line.find("fn").unwrap() } else { 0 };
            let mut prev = ' ';
            for ch in l[start..].chars() {
                match ch {
                    '(' | '[' | '<' => depth += 1,
                    '>' if prev == '-' => {}
                    ')' | ']' | '>' => depth -= 1,
                    ';' if depth <= 0 => break 'scan,
                    '{' if depth <= 0 => {
                        open = Some(m);
                        break 'scan;
                    }
                    _ => {}
                }
                prev = ch;
            }
        }
        let Some(open) = open else { continue };
        let mut braces = 0i64;
        let mut seen = false;
        for (m, l) in lines.iter().enumerate().skip(open) {
            for ch in l.chars() {
                match ch {
                    '{' => {
                        braces += 1;
                        seen = true;
                    }
                    '}' => braces -= 1,
                    _ => {}
                }
            }
            if seen && braces <= 0 {
                out.push((format!("{}:{} {name}", path.display(), n + 1), m - n + 1));
                break;
            }
        }
    }
    out
}

/// The lines of `path` that declare a public item (`pub` without a restriction, fields and
/// variants excluded: an item keyword follows).
fn public_items(path: &Path) -> Vec<String> {
    const ITEMS: [&str; 11] = [
        "fn", "struct", "enum", "trait", "mod", "use", "const", "static", "type", "union", "macro",
    ];
    let code = blank(&fs::read_to_string(path).unwrap());
    code.lines()
        .enumerate()
        .filter_map(|(n, l)| {
            let t = l.trim_start();
            let rest = t.strip_prefix("pub ")?;
            let first = rest
                .split_whitespace()
                .find(|w| !matches!(*w, "unsafe" | "async" | "extern"))?;
            ITEMS
                .contains(&first)
                .then(|| format!("{}:{}: {}", path.display(), n + 1, t))
        })
        .collect()
}

fn sources() -> Vec<PathBuf> {
    let mut files = Vec::new();
    rust_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut files,
    );
    files
}

#[test]
fn the_scan_measures_what_it_should() {
    let text = "fn a() {\n    let s = \"}}}\";\n    let c = '}';\n    // }\n}\n\
                pub fn b<'x>(v: &'x [u8]) -> Option<&'x u8>\nwhere\n    u8: Copy,\n{\n    /* { */\n    v.first()\n}\n\
                trait T {\n    fn c(&self) -> [u8; 1];\n    fn d(&self) -> [u8; 1] { [1] }\n}\n\
                pub(crate) struct S;\npub struct U { pub f: u8 }\n    pub use std::fmt;\n";
    let dir = std::env::temp_dir().join(format!("pulloff-shape-{}", std::process::id()));
    fs::create_dir_all(&dir).unwrap();
    let file = dir.join("probe.rs");
    fs::write(&file, text).unwrap();
    let lengths: Vec<(String, usize)> = function_lengths(&file)
        .into_iter()
        .map(|(k, v)| (k.rsplit(' ').next().unwrap().to_string(), v))
        .collect();
    let items = public_items(&file);
    fs::remove_dir_all(&dir).unwrap();
    assert_eq!(
        lengths,
        [
            ("a".to_string(), 5),
            ("b".to_string(), 7),
            ("d".to_string(), 1)
        ]
    );
    assert_eq!(items.len(), 3, "{items:#?}");
}

#[test]
fn no_function_in_src_is_longer_than_the_limit() {
    let long: Vec<String> = sources()
        .iter()
        .flat_map(|p| function_lengths(p))
        .filter(|(_, n)| *n > MAX_FUNCTION_LINES)
        .map(|(at, n)| format!("{at}: {n} lines"))
        .collect();
    assert!(
        long.is_empty(),
        "functions over {MAX_FUNCTION_LINES} lines:\n{}",
        long.join("\n")
    );
}

#[test]
fn the_public_surface_stays_small() {
    let items: Vec<String> = sources().iter().flat_map(|p| public_items(p)).collect();
    assert!(
        items.len() <= MAX_PUBLIC_ITEMS,
        "{} public item lines in src/ (at most {MAX_PUBLIC_ITEMS}):\n{}",
        items.len(),
        items.join("\n")
    );
}
