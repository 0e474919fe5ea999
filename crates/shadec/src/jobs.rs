//! The job files of examples/jobs/ against the command line they run: the
//! `shadec render ...` line of each is read out of the file, its variables
//! set as the scheduler sets them for every index, and parsed by this
//! binary's own clap definition, so a flag renamed or a shard count changed
//! on one side only fails here.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clap::Parser;

use crate::render::{FramePattern, Shard};
use crate::{Cli, Command};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(repo_root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// Splits a shell command line into words: blanks separate words, `'...'`
/// and `"..."` quote, a backslash escapes the next character (a backslash
/// and a line break join lines), `$NAME` and `${NAME}` are replaced from
/// `vars` outside single quotes. An unknown variable or an open quote is
/// an error.
fn shell_words(line: &str, vars: &BTreeMap<&str, String>) -> Result<Vec<String>, String> {
    let mut words = Vec::new();
    let mut word: Option<String> = None;
    let mut chars = line.chars().peekable();
    let mut quote: Option<char> = None;
    while let Some(c) = chars.next() {
        match (quote, c) {
            (Some('\''), '\'') | (Some('"'), '"') => quote = None,
            (Some('\''), c) => word.get_or_insert_default().push(c),
            (None, '\'' | '"') => {
                quote = Some(c);
                word.get_or_insert_default();
            }
            (_, '\\') => match chars.next() {
                Some('\n') => {}
                Some(n) => word.get_or_insert_default().push(n),
                None => return Err("a backslash at the end".into()),
            },
            (_, '$') => {
                let braced = chars.peek() == Some(&'{');
                if braced {
                    chars.next();
                }
                let mut name = String::new();
                while let Some(&n) = chars.peek() {
                    if !(n.is_ascii_alphanumeric() || n == '_') {
                        break;
                    }
                    name.push(n);
                    chars.next();
                }
                if braced && chars.next() != Some('}') {
                    return Err(format!("`${{{name}` is not closed"));
                }
                let value = vars.get(name.as_str()).ok_or_else(|| format!("unknown variable `{name}`"))?;
                word.get_or_insert_default().push_str(value);
            }
            (None, c) if c.is_whitespace() => words.extend(word.take()),
            (_, c) => word.get_or_insert_default().push(c),
        }
    }
    if quote.is_some() {
        return Err("an open quote".into());
    }
    words.extend(word);
    Ok(words)
}

/// The `shadec render` line of a shell script, with its continuation lines.
fn script_command(text: &str) -> String {
    let mut lines = text.lines().skip_while(|l| !l.contains("shadec render"));
    let mut command = String::new();
    for line in lines.by_ref() {
        command.push_str(line);
        command.push('\n');
        if !line.trim_end().ends_with('\\') {
            break;
        }
    }
    assert!(!command.is_empty(), "no `shadec render` line");
    command
}

/// The `shadec render` line of a YAML folded block (`>-`): it and the lines
/// after it indented as far, joined by spaces.
fn yaml_command(text: &str) -> String {
    let indent = |l: &str| l.len() - l.trim_start().len();
    let mut lines = text.lines().skip_while(|l| !l.contains("shadec render"));
    let first = lines.next().expect("no `shadec render` line");
    let mut command = first.trim().to_string();
    for line in lines.take_while(|l| !l.trim().is_empty() && indent(l) >= indent(first)) {
        command.push(' ');
        command.push_str(line.trim());
    }
    command
}

/// The value of the first `key: value` line of a YAML text.
fn yaml_value<'a>(text: &'a str, key: &str) -> &'a str {
    text.lines()
        .find_map(|l| l.trim().strip_prefix(key)?.strip_prefix(':'))
        .unwrap_or_else(|| panic!("no `{key}:`"))
        .trim()
}

/// The parts of YAML the job file is written in: no tabs; every line a
/// comment, `key:`, `key: value` or `- item` (a list item may start a
/// mapping), or a line of a block scalar (after `key: >-`, `- >-` or `|`,
/// indented deeper); indentation by two spaces.
fn assert_plain_yaml(text: &str) {
    let indent = |l: &str| l.len() - l.trim_start().len();
    let mut block: Option<usize> = None;
    for (n, line) in text.lines().enumerate() {
        let n = n + 1;
        assert!(!line.contains('\t'), "line {n}: a tab");
        let body = line.trim();
        if body.is_empty() || body.starts_with('#') {
            continue;
        }
        if let Some(i) = block {
            if indent(line) > i {
                continue;
            }
            block = None;
        }
        assert_eq!(indent(line) % 2, 0, "line {n}: indented by {}", indent(line));
        let mut item = body;
        while let Some(rest) = item.strip_prefix("- ") {
            item = rest.trim_start();
        }
        if [">-", ">", "|", "|-"].iter().any(|b| item == *b || item.ends_with(&format!(": {b}"))) {
            block = Some(indent(line));
            continue;
        }
        if item != body && !item.contains(": ") && !item.ends_with(':') {
            continue; // a scalar list item
        }
        let key = item.split(':').next().unwrap_or("");
        let key_ok = !key.is_empty() && key.chars().all(|c| c.is_ascii_alphanumeric() || "_.-/".contains(c));
        assert!(key_ok && (item.ends_with(':') || item[key.len()..].starts_with(": ")), "line {n}: `{body}`");
    }
}

/// Parses `words` as this binary's command line and checks that it renders
/// the shard `want` of a range of frames, skipping the frames that exist,
/// into a frame pattern, from a scene that exists.
fn assert_renders_shard(file: &str, words: &[String], want: Shard) {
    assert_eq!(words.get(..2), Some(&["shadec".to_string(), "render".to_string()][..]), "{file}: {words:?}");
    let cli = Cli::try_parse_from(words).unwrap_or_else(|e| panic!("{file}: {words:?}:\n{e}"));
    let Command::Render { scene, output, frames, shard, skip_existing, .. } = cli.command else {
        panic!("{file}: not `render`");
    };
    assert_eq!(shard, Some(want), "{file}");
    assert!(frames.is_some(), "{file}: no --frames");
    assert!(skip_existing, "{file}: no --skip-existing (a rerun would render every frame again)");
    FramePattern::parse(&output).unwrap_or_else(|e| panic!("{file}: {e}"));
    let scene = scene.unwrap_or_else(|| panic!("{file}: no scene"));
    assert!(repo_root().join(&scene).is_file(), "{file}: `{}` is not a scene of the repository", scene.display());
}

#[test]
fn the_slurm_array_runs_one_shard_per_task() {
    let file = "examples/jobs/render-shot.slurm";
    let text = read(file);
    let array = text.lines().find_map(|l| l.strip_prefix("#SBATCH --array=")).expect("#SBATCH --array=");
    let (first, last) = array.trim().split_once('-').expect("--array=0-(N-1)");
    assert_eq!(first, "0", "{file}: the array starts at 0");
    let count: u32 = last.parse::<u32>().expect("--array=0-(N-1)") + 1;
    assert!(count > 1, "{file}");
    let command = script_command(&text);
    for task in 0..count {
        let vars =
            BTreeMap::from([("SLURM_ARRAY_TASK_ID", task.to_string()), ("SLURM_ARRAY_TASK_COUNT", count.to_string())]);
        let words = shell_words(&command, &vars).unwrap_or_else(|e| panic!("{file}: {e}"));
        let words: Vec<String> = words.into_iter().skip_while(|w| w == "exec").collect();
        assert_renders_shard(file, &words, Shard { index: task, count });
    }
}

/// `text` with every run of blanks and backslash-newlines as one space.
fn one_line(text: &str) -> String {
    text.replace("\\\n", " ").split_whitespace().collect::<Vec<_>>().join(" ")
}

#[test]
fn the_docs_quote_the_slurm_line_as_it_is() {
    let command = script_command(&read("examples/jobs/render-shot.slurm"));
    let command = one_line(&command);
    let command = command.strip_prefix("exec ").unwrap_or(&command);
    assert!(one_line(&read("docs/scenes.md")).contains(command), "docs/scenes.md does not quote `{command}`");
}

#[test]
fn the_kubernetes_indexed_job_runs_one_shard_per_index() {
    let file = "examples/jobs/render-shot.yaml";
    let text = read(file);
    assert_plain_yaml(&text);
    assert_eq!(yaml_value(&text, "apiVersion"), "batch/v1", "{file}");
    assert_eq!(yaml_value(&text, "kind"), "Job", "{file}");
    assert_eq!(yaml_value(&text, "completionMode"), "Indexed", "{file}");
    assert_eq!(yaml_value(&text, "restartPolicy"), "Never", "{file}");
    let count: u32 = yaml_value(&text, "completions").parse().expect("completions: N");
    assert!(count > 1, "{file}");
    let command = yaml_command(&text);
    // One index past the last must be refused: the N of --shard is `completions`.
    for index in 0..=count {
        let vars = BTreeMap::from([("JOB_COMPLETION_INDEX", index.to_string())]);
        let words = shell_words(&command, &vars).unwrap_or_else(|e| panic!("{file}: {e}"));
        let words: Vec<String> = words.into_iter().skip_while(|w| w == "exec").collect();
        if index == count {
            assert!(Cli::try_parse_from(&words).is_err(), "{file}: index {index} of {count} accepted");
        } else {
            assert_renders_shard(file, &words, Shard { index, count });
        }
    }
}

#[test]
fn shell_words_quote_expand_and_refuse() {
    let vars = BTreeMap::from([("K", "3".to_string())]);
    let words = shell_words("a \"$K/${K}\" 'x $y' b\\\n  c\\ d", &vars).unwrap();
    assert_eq!(words, ["a", "3/3", "x $y", "b", "c d"]);
    assert!(shell_words("$NOPE", &vars).is_err());
    assert!(shell_words("\"open", &vars).is_err());
}
