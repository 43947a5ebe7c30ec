//! Docs that cannot drift (issue 22): every ```` ```console ```` block of README.md and
//! docs/*.md is run against the real binary and its output compared, and every picture those
//! commands write under `docs/img/` must equal the committed one byte for byte.
//!
//! A block (trycmd's syntax, so the files read as ordinary terminal sessions):
//!
//! ```text
//! $ confmap query out/double-turret-5deg.cspace --at 40,-10,320,50
//! free at [40.0, -10.0, 320.0, 50.0] (grid [8, 0, 64, 12])
//! $ confmap build -o no/such/x.cspace
//! ? 2
//! ```
//!
//! - `$ ` starts a command (run by bash, so `| head`, `2>&1` and `&&` work; `> ` continues it),
//!   `? N` right below it is the expected exit code (default 0); the lines up to the next `$`
//!   are its expected stdout (stderr only where the command says `2>&1`).
//! - Placeholders: `[..]` stands for any text within a line (timings, paths), a line `...` for
//!   any number of lines.
//! - All blocks of one file run in order in one fresh temp folder, with `confmap` on PATH, the
//!   repository's `scenarios/` copied in and an empty `docs/img/`; scenes come from the binary
//!   (`confmap scenes`), so the checkout's `meshes/` is not needed.
//! - ```` ```console long ```` marks a block too slow for CI (W6, GPU clearance, minutes): run
//!   by the ignored test only (`cargo test --release --test docs -- --ignored`).
//! - `CONFMAP_DOCS_BLESS=1` copies regenerated pictures over the committed ones.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

#[derive(Debug)]
struct Cmd {
    line: usize,
    command: String,
    code: i32,
    expected: Vec<String>,
}

#[derive(Debug)]
struct Block {
    long: bool,
    cmds: Vec<Cmd>,
}

/// The console blocks of one markdown text.
fn blocks(text: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut cur: Option<Block> = None;
    // A fence inside a list item is indented: its lines lose that indentation.
    let mut indent = 0;
    for (i, raw) in text.lines().enumerate() {
        let l = raw.trim_end();
        if let Some(b) = cur.as_mut() {
            let pad = l.len() - l.trim_start().len();
            let l = &l[pad.min(indent)..];
            if l.trim_start() == "```" {
                out.push(cur.take().unwrap());
                continue;
            }
            if let Some(c) = l.strip_prefix("$ ") {
                b.cmds.push(Cmd {
                    line: i + 1,
                    command: c.to_string(),
                    code: 0,
                    expected: Vec::new(),
                });
            } else if let Some(cmd) = b.cmds.last_mut() {
                if let Some(c) = l.strip_prefix("> ").filter(|_| cmd.expected.is_empty()) {
                    cmd.command.push('\n');
                    cmd.command.push_str(c);
                } else if let Some(c) = l.strip_prefix("? ").filter(|_| cmd.expected.is_empty()) {
                    cmd.code = c.trim().parse().expect("exit code after `? `");
                } else {
                    cmd.expected.push(l.to_string());
                }
            } else {
                panic!("line {}: a console block must start with `$ `", i + 1);
            }
            continue;
        }
        if let Some(info) = l.trim_start().strip_prefix("```console") {
            indent = l.len() - l.trim_start().len();
            cur = Some(Block {
                long: info.split_whitespace().any(|w| w == "long"),
                cmds: Vec::new(),
            });
        }
    }
    assert!(cur.is_none(), "unclosed console block");
    out
}

/// `[..]` in `pat` matches any text of `line`.
fn line_matches(pat: &str, line: &str) -> bool {
    let parts: Vec<&str> = pat.split("[..]").collect();
    if parts.len() == 1 {
        return pat == line;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !line.starts_with(first) || line.len() < first.len() + last.len() || !line.ends_with(last) {
        return false;
    }
    let mut rest = &line[first.len()..line.len() - last.len()];
    for p in &parts[1..parts.len() - 1] {
        match rest.find(p) {
            Some(k) => rest = &rest[k + p.len()..],
            None => return false,
        }
    }
    true
}

/// Expected lines (with `...` lines) against actual ones.
fn lines_match(exp: &[String], act: &[&str]) -> bool {
    match exp.split_first() {
        None => act.is_empty(),
        Some((e, rest)) if e == "..." => (0..=act.len()).any(|k| lines_match(rest, &act[k..])),
        Some((e, rest)) => {
            !act.is_empty() && line_matches(e, act[0]) && lines_match(rest, &act[1..])
        }
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), dst).unwrap();
        }
    }
}

/// The markdown files whose commands are tested.
fn doc_files() -> Vec<PathBuf> {
    let mut v = vec![Path::new(ROOT).join("README.md")];
    let mut d: Vec<PathBuf> = std::fs::read_dir(Path::new(ROOT).join("docs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    d.sort();
    v.extend(d);
    v
}

/// Run the blocks of every doc (`long` ones too when `long`); returns the failures.
fn run_docs(long: bool) -> (usize, Vec<String>) {
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_confmap"))
        .parent()
        .unwrap()
        .to_path_buf();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let bless = std::env::var("CONFMAP_DOCS_BLESS").is_ok_and(|v| v == "1");
    let mut fails = Vec::new();
    let mut ran = 0;
    for doc in doc_files() {
        let name = doc.strip_prefix(ROOT).unwrap().display().to_string();
        let bs = blocks(&std::fs::read_to_string(&doc).unwrap());
        if !bs.iter().any(|b| long || !b.long) {
            continue;
        }
        let tmp = tempfile::tempdir().unwrap();
        copy_dir(
            &Path::new(ROOT).join("scenarios"),
            &tmp.path().join("scenarios"),
        );
        std::fs::create_dir_all(tmp.path().join("docs/img")).unwrap();
        for b in bs.iter().filter(|b| long || !b.long) {
            for c in &b.cmds {
                ran += 1;
                let o = Command::new("bash")
                    .args(["-c", &c.command])
                    .current_dir(tmp.path())
                    .env("PATH", &path)
                    .env("COLUMNS", "100")
                    .output()
                    .unwrap();
                let stdout = String::from_utf8_lossy(&o.stdout);
                let act: Vec<&str> = stdout.lines().map(str::trim_end).collect();
                let code = o.status.code().unwrap_or(-1);
                if code != c.code || !lines_match(&c.expected, &act) {
                    fails.push(format!(
                        "{name}:{}: `{}`\n  exit {code} (documented {})\n  --- documented\n{}\n  --- got\n{}\n  --- stderr\n{}",
                        c.line,
                        c.command,
                        c.code,
                        c.expected.join("\n"),
                        act.join("\n"),
                        String::from_utf8_lossy(&o.stderr).trim_end()
                    ));
                }
            }
        }
        // Pictures: what the commands drew must be what the docs show.
        for e in std::fs::read_dir(tmp.path().join("docs/img"))
            .unwrap()
            .flatten()
        {
            let committed = Path::new(ROOT).join("docs/img").join(e.file_name());
            let made = std::fs::read(e.path()).unwrap();
            if std::fs::read(&committed).ok().as_deref() != Some(&made[..]) {
                if bless {
                    std::fs::write(&committed, &made).unwrap();
                } else {
                    fails.push(format!(
                        "{name}: docs/img/{} differs from what its command draws \
                         (CONFMAP_DOCS_BLESS=1 cargo test --test docs updates it)",
                        e.file_name().to_string_lossy()
                    ));
                }
            }
        }
    }
    (ran, fails)
}

#[test]
fn documented_commands_print_what_the_docs_say() {
    let (ran, fails) = run_docs(false);
    assert!(ran >= 10, "only {ran} documented commands found");
    assert!(
        fails.is_empty(),
        "{} of {ran} documented commands drifted:\n\n{}",
        fails.len(),
        fails.join("\n\n")
    );
}

#[test]
#[ignore = "long documented examples (W6, GPU clearance): cargo test --release --test docs -- --ignored"]
fn documented_long_commands_print_what_the_docs_say() {
    let (ran, fails) = run_docs(true);
    assert!(
        fails.is_empty(),
        "{} of {ran} documented commands drifted:\n\n{}",
        fails.len(),
        fails.join("\n\n")
    );
}

/// The repository's copy of the interface contract follows shared/spec/contract.md, where that
/// is beside the checkout (the sessions' and CI's layout).
#[test]
fn contract_copy_follows_the_shared_spec() {
    let shared = Path::new(ROOT).join("../shared/spec/contract.md");
    let copy = std::fs::read_to_string(Path::new(ROOT).join("docs/contract.md")).unwrap();
    match std::fs::read_to_string(&shared) {
        Ok(s) => assert!(
            s == copy,
            "docs/contract.md differs from {}: copy it over",
            shared.display()
        ),
        Err(_) => eprintln!(
            "\n!!! {} not found: docs/contract.md not compared\n",
            shared.display()
        ),
    }
    let readme = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap();
    assert!(
        readme.contains("(docs/contract.md)") && !readme.contains("../shared/"),
        "README links the contract outside the repository"
    );
}

#[test]
fn the_harness_matches_as_documented() {
    let b = blocks("x\n```console\n$ a \\\n> b\n? 2\nout [..] s\n...\nend\n```\n  ```console long\n  $ c\n     d\n  ```\n");
    assert_eq!(b.len(), 2);
    assert_eq!(b[1].cmds[0].expected, ["   d"]);
    assert!(!b[0].long && b[1].long);
    assert_eq!(b[0].cmds[0].command, "a \\\nb");
    assert_eq!(b[0].cmds[0].code, 2);
    let e = &b[0].cmds[0].expected;
    assert!(lines_match(e, &["out 1.5 s", "x", "y", "end"]));
    assert!(lines_match(e, &["out 1.5 s", "end"]));
    assert!(!lines_match(e, &["out 1.5 s"]));
    assert!(!lines_match(e, &["out 1.5 ms!", "end"]));
    assert!(line_matches("a[..]b[..]c", "a12b34c") && !line_matches("a[..]b[..]c", "a12c34b"));
}
