//! `contourlab docs` (hidden): the reference pages generated from the code, and the check that
//! every `contourlab ...` command line in the docs is one the binary takes. The docs test
//! (`app/tests/docs.rs`) compares the pages in `docs/` with these and runs the check, so the
//! docs cannot drift from the code silently.

use super::{Cli, out};
use anyhow::{Result, bail};
use clap::{Arg, ArgAction, CommandFactory, Parser};
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct DocsArgs {
    #[command(subcommand)]
    what: DocsCommand,
}

#[derive(clap::Subcommand)]
enum DocsCommand {
    /// Every subcommand and flag, from the command line's own definition (docs/cli.md).
    Cli,
    /// The metrics table (docs/metrics.md).
    Metrics,
    /// The signal table: the columns of a CSV recording (docs/recordings.md).
    Signals,
    /// The stop kinds with their CSV codes (docs/recordings.md).
    StopKinds,
    /// Parses every `contourlab ...` (or `cargo run --release -- ...`) line of the fenced code
    /// blocks of these Markdown files with the real command line; names each one it refuses.
    CheckCommands {
        /// Markdown files.
        files: Vec<PathBuf>,
    },
}

pub(crate) fn docs_cmd(a: DocsArgs) -> Result<()> {
    match a.what {
        DocsCommand::Cli => out!("{}", cli_markdown().trim_end())?,
        DocsCommand::Metrics => out!("{}", sim::metrics::metrics_table_markdown().trim_end())?,
        DocsCommand::Signals => out!("{}", signals_markdown().trim_end())?,
        DocsCommand::StopKinds => out!("{}", stop_kinds_markdown().trim_end())?,
        DocsCommand::CheckCommands { files } => {
            let mut refused = Vec::new();
            let mut checked = 0;
            for f in &files {
                let text = std::fs::read_to_string(f)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?;
                for (line, args) in command_lines(&text) {
                    checked += 1;
                    if let Err(e) = Cli::try_parse_from(&args) {
                        let first = e.to_string().lines().next().unwrap_or("").to_string();
                        refused.push(format!(
                            "{}:{line}: `{}`: {first}",
                            f.display(),
                            args.join(" ")
                        ));
                    }
                }
            }
            if !refused.is_empty() {
                bail!(
                    "{} of {checked} command lines are not the binary's:\n{}",
                    refused.len(),
                    refused.join("\n")
                );
            }
            out!("{checked} command lines parse")?;
        }
    }
    Ok(())
}

/// The command lines of the fenced code blocks of a Markdown text (but those marked as
/// `text`, `json`, `toml` and other non-shell languages), with their line numbers: each line
/// that runs `contourlab` (directly, as `target/.../contourlab`, or through `cargo run
/// --release --`), cut at a comment, a pipe, a redirection or `&&`, split like a shell splits
/// words (quotes kept together), with `contourlab` as the first word.
pub(crate) fn command_lines(markdown: &str) -> Vec<(usize, Vec<String>)> {
    let mut out = Vec::new();
    let mut in_block = false;
    let mut shell = false;
    for (i, line) in markdown.lines().enumerate() {
        let t = line.trim_start();
        if let Some(lang) = t.strip_prefix("```") {
            in_block = !in_block;
            shell = matches!(lang.trim(), "" | "sh" | "bash" | "shell" | "console");
            continue;
        }
        if !in_block || !shell {
            continue;
        }
        let words = shell_words(t);
        let start = words
            .iter()
            .position(|w| !w.contains('=') && (w == "contourlab" || w.ends_with("/contourlab")));
        let cargo = words
            .windows(3)
            .position(|w| w[0] == "cargo" && w[1] == "run" && w[2] == "--release");
        let args: Vec<String> = match (start, cargo) {
            (_, Some(c)) => {
                // `cargo run --release [-- ARGS]`: without `--` it is the window.
                let rest = &words[c + 3..];
                match rest.iter().position(|w| w == "--") {
                    Some(d) => rest[d + 1..].to_vec(),
                    None => Vec::new(),
                }
            }
            (Some(s), None) => words[s + 1..].to_vec(),
            (None, None) => continue,
        };
        let args: Vec<String> = args
            .into_iter()
            .take_while(|w| !matches!(w.as_str(), "|" | "&&" | ">" | "2>&1" | ">>" | "&"))
            .take_while(|w| !w.starts_with('>') && !w.starts_with("2>"))
            .collect();
        let mut full = vec!["contourlab".to_string()];
        full.extend(args);
        out.push((i + 1, full));
    }
    out
}

/// Words of a shell line: split at spaces, quotes keep words together (and are removed), a
/// `#` at a word's start ends the line.
fn shell_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut quote: Option<char> = None;
    let mut in_word = false;
    for c in line.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => word.push(c),
            (None, '\'' | '"') => {
                quote = Some(c);
                in_word = true;
            }
            (None, '#') if !in_word => break,
            (None, c) if c.is_whitespace() => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            (None, c) => {
                word.push(c);
                in_word = true;
            }
        }
    }
    if in_word {
        words.push(word);
    }
    words
}

/// The command line's reference in Markdown: for `contourlab` and every subcommand (nested
/// ones too), its description, its usage and a table of its arguments and flags with their
/// help and defaults. Hidden commands and flags are left out.
pub(crate) fn cli_markdown() -> String {
    let mut cmd = Cli::command();
    cmd.build();
    let mut s = String::new();
    command_markdown(&mut s, &cmd, "contourlab");
    s
}

fn command_markdown(s: &mut String, cmd: &clap::Command, path: &str) {
    let depth = path.split(' ').count();
    let heading = "#".repeat(depth.min(3) + 1);
    let _ = writeln!(s, "{heading} `{path}`\n");
    if let Some(about) = cmd.get_long_about().or(cmd.get_about()) {
        let _ = writeln!(s, "{}\n", about.to_string().trim());
    }
    let usage = cmd.clone().render_usage().to_string();
    // One usage per line (a command with subcommands has two), each as clap writes it.
    let usage: Vec<&str> = usage
        .lines()
        .map(|l| l.trim().trim_start_matches("Usage:").trim())
        .filter(|l| !l.is_empty())
        .collect();
    let _ = writeln!(s, "```text\n{}\n```\n", usage.join("\n"));
    let args: Vec<&Arg> = cmd
        .get_arguments()
        .filter(|a| !a.is_hide_set() && a.get_id() != "help" && a.get_id() != "version")
        .collect();
    if !args.is_empty() {
        let _ = writeln!(s, "| argument | meaning | default |\n|---|---|---|");
        for a in args {
            let _ = writeln!(
                s,
                "| {} | {} | {} |",
                arg_name(a),
                a.get_help()
                    .map(|h| h.to_string().replace('|', "\\|").replace('\n', " "))
                    .unwrap_or_default(),
                defaults(a)
            );
        }
        s.push('\n');
    }
    let subs: Vec<&clap::Command> = cmd
        .get_subcommands()
        .filter(|c| !c.is_hide_set() && c.get_name() != "help")
        .collect();
    if !subs.is_empty() && depth == 1 {
        let _ = writeln!(s, "| command | what it does |\n|---|---|");
        for c in &subs {
            let _ = writeln!(
                s,
                "| [`{}`](#{}) | {} |",
                c.get_name(),
                anchor(&format!("{path} {}", c.get_name())),
                c.get_about().map(|h| h.to_string()).unwrap_or_default()
            );
        }
        s.push('\n');
    }
    for c in subs {
        command_markdown(s, c, &format!("{path} {}", c.get_name()));
    }
}

/// The anchor GitHub gives the heading `` `path` ``.
fn anchor(path: &str) -> String {
    path.chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c.to_ascii_lowercase()),
            _ => None,
        })
        .collect()
}

/// `--seed <SEED>`, `-h, --help`, `<FILE>`.
fn arg_name(a: &Arg) -> String {
    let takes_value = matches!(a.get_action(), ArgAction::Set | ArgAction::Append);
    let value = a
        .get_value_names()
        .and_then(|v| v.first())
        .map_or_else(|| a.get_id().as_str().to_uppercase(), |v| v.to_string());
    let mut name = match (a.get_short(), a.get_long()) {
        (Some(sh), Some(l)) => format!("`-{sh}, --{l}"),
        (None, Some(l)) => format!("`--{l}"),
        (Some(sh), None) => format!("`-{sh}"),
        (None, None) => return format!("`<{value}>`"),
    };
    if takes_value {
        let _ = write!(name, " <{value}>");
    }
    name.push('`');
    if matches!(a.get_action(), ArgAction::Append) {
        name.push_str(" (repeatable)");
    }
    name
}

fn defaults(a: &Arg) -> String {
    if matches!(a.get_action(), ArgAction::SetTrue | ArgAction::SetFalse) {
        return String::new();
    }
    let d: Vec<String> = a
        .get_default_values()
        .iter()
        .map(|v| format!("`{}`", v.to_string_lossy()))
        .collect();
    d.join(", ")
}

/// The signal table: every column of a CSV recording with its unit and, for the plotted
/// ones, the plot it is drawn in.
pub(crate) fn signals_markdown() -> String {
    let mut s = String::from("| column | unit | plot |\n|---|---|---|\n");
    for sig in sim::signals::SIGNALS {
        let plot = sig.plot.map_or(String::new(), |p| {
            format!("{} ({})", p.group.name(), p.label)
        });
        let _ = writeln!(s, "| `{}` | {} | {} |", sig.name, sig.unit, plot);
    }
    s
}

/// The stop kinds: name, CSV code, whether a fault, whether the drives go off.
pub(crate) fn stop_kinds_markdown() -> String {
    let mut s = String::from(
        "| `stop_kind` | `stop_code` | fault | drives |\n|---|---|---|---|\n| (not stopped) | 0 | | |\n",
    );
    for k in control::StopKind::ALL {
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} |",
            k.name(),
            k.code(),
            if k.is_fault() { "yes" } else { "no" },
            if k.drives_off() { "off" } else { "brake" }
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_lines_are_found_and_cut_like_a_shell_cuts_them() {
        let md = "text contourlab run\n```sh\ncargo run --release          # the window\n\
                  cargo run --release -- run --seed 3 --json | jq .metrics\n\
                  contourlab run --params \"my file.toml\" > out.txt # comment\n\
                  CONTOURLAB_BIN=target/debug/contourlab .ci/gui-check\n\
                  ```\n";
        let lines = command_lines(md);
        let got: Vec<(usize, String)> = lines.iter().map(|(n, a)| (*n, a.join(" "))).collect();
        assert_eq!(
            got,
            [
                (3, "contourlab".to_string()),
                (4, "contourlab run --seed 3 --json".to_string()),
                (5, "contourlab run --params my file.toml".to_string()),
            ]
        );
        assert_eq!(lines[2].1[3], "my file.toml");
        assert!(Cli::try_parse_from(&lines[1].1).is_ok());
        assert!(Cli::try_parse_from(["contourlab", "run", "--no-such-flag"]).is_err());
    }
}
