//! Shared plumbing of the pointlight binaries: flag structs per subcommand and the
//! mapping from errors to exit codes. No maths lives here.

pub mod analyze;
pub mod annotate;
pub mod detect;
pub mod export_bvh;
pub mod extract;
pub mod fit;
pub mod gmm;
pub mod import;
pub mod reconstruct;

use clap::{CommandFactory, FromArgMatches, Subcommand};
use pointlight_skeleton::{InputError, InputErrorKind};
use std::ffi::OsStr;
use std::fmt::Display;
use std::path::{Path, PathBuf};

/// What `reconstruct` runs: a subcommand, or without one the reconstruction itself.
pub enum ReconstructRun {
    Command(ReconstructCommand),
    Reconstruct(reconstruct::Args),
}

// The subcommands of `reconstruct`. A plain comment: a doc comment would become the help text of
// `reconstruct` itself, and each subcommand's help is its flag struct's.
#[derive(Subcommand, Debug)]
pub enum ReconstructCommand {
    ExportBvh(export_bvh::Args),
    Analyze(analyze::Args),
    Import(import::Args),
    Detect(detect::Args),
    Annotate(annotate::Args),
}

/// `reconstruct`'s command line: the reconstruction's flags, and the subcommands beside them.
pub fn reconstruct_command() -> clap::Command {
    ReconstructCommand::augment_subcommands(reconstruct::Args::command())
        .subcommand_negates_reqs(true)
        .args_conflicts_with_subcommands(true)
        // A bare `reconstruct` shows what it does and its subcommands, not a missing-argument error.
        .arg_required_else_help(true)
}

/// Parses `reconstruct`'s arguments (program name first), or the usage error clap prints (exit 2).
/// A first argument that names no file but is a subcommand's name misspelt (edit distance 1 or 2)
/// is refused as an unknown subcommand, with the closest name suggested.
pub fn parse_reconstruct(args: Vec<std::ffi::OsString>) -> Result<ReconstructRun, clap::Error> {
    let mut command = reconstruct_command();
    if let Some(error) = args.get(1).and_then(|first| misspelt_subcommand(&mut command, first)) {
        return Err(error);
    }
    let matches = command.try_get_matches_from_mut(args)?;
    let run = if matches.subcommand().is_some() {
        ReconstructCommand::from_arg_matches(&matches).map(ReconstructRun::Command)
    } else {
        reconstruct::Args::from_arg_matches(&matches).map(ReconstructRun::Reconstruct)
    };
    run.map_err(|e| e.format(&mut command))
}

fn misspelt_subcommand(command: &mut clap::Command, first: &OsStr) -> Option<clap::Error> {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    let given = first.to_str().filter(|a| !a.starts_with('-') && !Path::new(a).exists())?;
    let names: Vec<String> = command.get_subcommands().map(|s| s.get_name().to_string()).collect();
    // A subcommand's first word (`export` for `export-bvh`) before the nearest by edit distance.
    let by_prefix = names.iter().find(|n| n.split('-').next() == Some(given) && n.as_str() != given).cloned();
    let closest = match by_prefix {
        Some(name) => name,
        None => {
            let (distance, closest) = names.iter().map(|n| (strsim::levenshtein(given, n), n.clone())).min()?;
            if !(1..=2).contains(&distance) {
                return None;
            }
            closest
        }
    };
    let mut error = clap::Error::new(ErrorKind::InvalidSubcommand).with_cmd(command);
    error.insert(ContextKind::InvalidSubcommand, ContextValue::String(given.to_string()));
    error.insert(ContextKind::SuggestedSubcommand, ContextValue::Strings(vec![closest]));
    error.insert(ContextKind::Usage, ContextValue::StyledStr(command.render_usage()));
    Some(error)
}

/// Why a command failed, and the exit code it maps to.
#[derive(Debug)]
pub struct Failure {
    pub code: i32,
    pub message: String,
}

impl Failure {
    /// Bad input from the user (a file, a flag, a value): exit code 2.
    pub fn input(error: impl Display) -> Failure {
        Failure { code: 2, message: error.to_string() }
    }

    /// Standard output closed by its reader (`| head`): no failure, so the run ends quietly with
    /// exit code 0, as a filter's should.
    pub fn output_closed() -> Failure {
        Failure { code: 0, message: String::new() }
    }

    /// Anything else (an I/O error writing output, an internal fault): exit code 1.
    pub fn other(error: impl Display) -> Failure {
        Failure { code: 1, message: error.to_string() }
    }

    /// The same failure, with what to do instead on a line of its own.
    pub fn with_hint(self, hint: &str) -> Failure {
        Failure { message: format!("{}\n  {hint}", self.message), ..self }
    }
}

/// The exit code of each kind of bad input, the one place that decides it: every kind is the
/// user's to fix (a flag, a file's content, a file that cannot be read), so all are 2.
pub fn input_exit_code(kind: InputErrorKind) -> i32 {
    match kind {
        InputErrorKind::Parameter
        | InputErrorKind::Value
        | InputErrorKind::Syntax
        | InputErrorKind::Version
        | InputErrorKind::Io => 2,
    }
}

impl From<InputError> for Failure {
    fn from(error: InputError) -> Failure {
        Failure { code: input_exit_code(error.kind()), message: error.to_string() }
    }
}

/// Reads a pose3d input; a 2D (pose2d) file given by mistake is named as such, with what to run.
pub fn read_pose3d(path: &Path) -> Result<pointlight_skeleton::pose3d::Document, Failure> {
    pointlight_skeleton::pose3d::Document::read(path).map_err(|e| {
        if pointlight_skeleton::pose2d::Document::read(path).is_ok() {
            Failure::input(format!(
                "{}: this is a pose2d (2D) file; run `reconstruct {}` on it first",
                path.display(),
                path.display()
            ))
        } else {
            Failure::from(e)
        }
    })
}

/// A failed write of `output`: a path refused for what it is (a folder, a folder of other
/// files) is a bad flag, exit 2; a write that failed (a full disk, `/dev/full`) is exit 1; standard
/// output closed by its reader is no failure ([`Failure::output_closed`]).
pub fn output_failure(output: &Path, error: std::io::Error) -> Failure {
    if output.as_os_str() == pointlight_fileio::STDOUT && error.kind() == std::io::ErrorKind::BrokenPipe {
        return Failure::output_closed();
    }
    let message = format!("{}: {error}", shown(output));
    if error.kind() == std::io::ErrorKind::InvalidInput {
        Failure::input(message)
    } else {
        Failure::other(message)
    }
}

/// Refuses to write `output` over one of the `inputs`: the same file by identity (device and
/// inode, so `./a.json`, a hard link or a symlink to it count), which the write would destroy.
pub fn refuse_overwriting(output: &Path, inputs: &[&Path]) -> Result<(), Failure> {
    match inputs.iter().find(|input| same_file(input, output)) {
        Some(input) => Err(Failure::input(format!(
            "{}: is the input {}; writing it would destroy it: give another output",
            shown(output),
            input.display()
        ))),
        None => Ok(()),
    }
}

/// Checks, before any work, that the file `output` can be written and is none of the `inputs`
/// ([`refuse_overwriting`]): a missing or unwritable folder is a bad `-o` (exit 2), found now
/// rather than after a long run.
pub fn check_output(output: &Path, inputs: &[&Path]) -> Result<(), Failure> {
    refuse_overwriting(output, inputs)?;
    // An input folder's files are read by a walk whose filter this does not know: an existing
    // file anywhere inside one may be among them.
    let inside = |folder: &&&Path| {
        folder.is_dir()
            && output.is_file()
            && matches!((output.canonicalize(), folder.canonicalize()), (Ok(o), Ok(f)) if o.starts_with(&f))
    };
    if let Some(folder) = inputs.iter().find(inside) {
        return Err(Failure::input(format!(
            "{}: is a file inside the input folder {}, whose files this run reads: writing it could destroy one; \
             give an output outside that folder",
            shown(output),
            folder.display()
        )));
    }
    pointlight_fileio::check_writable(output)
        .map_err(|e| Failure::input(format!("{}: cannot be written: {e}", shown(output))))
}

/// [`check_output`] for an output folder: none of the `names` it will hold is an input, and
/// [`pointlight_fileio::check_folder_writable`] says the folder can be written. An existing
/// folder is written into when `names` is empty (a tree mirrored there), else replaced.
pub fn check_output_folder(output: &Path, names: &[&str], inputs: &[&Path]) -> Result<(), Failure> {
    for name in names {
        refuse_overwriting(&output.join(name), inputs)?;
    }
    let checked = if names.is_empty() && output.is_dir() {
        pointlight_fileio::check_writable(&output.join("probe"))
    } else {
        pointlight_fileio::check_folder_writable(output, names)
    };
    checked.map_err(|e| Failure::input(format!("{}: cannot be written: {e}", shown(output))))
}

/// A flag's finite number of at least 0.
pub(crate) fn non_negative(text: &str) -> Result<f64, String> {
    text.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v >= 0.0)
        .ok_or_else(|| format!("{text:?} is not a finite number of at least 0"))
}

/// A flag's finite number above 0.
pub(crate) fn positive(text: &str) -> Result<f64, String> {
    non_negative(text).ok().filter(|v| *v > 0.0).ok_or_else(|| format!("{text:?} is not a finite number above 0"))
}

/// What a folder walk says of the folders it met again through links (walked once).
pub fn walked_once_note(folders: &[PathBuf]) -> Option<String> {
    let listed: Vec<String> = folders.iter().take(10).map(|f| format!("  {}", f.display())).collect();
    let more = folders.len().saturating_sub(listed.len());
    (!folders.is_empty()).then(|| {
        format!(
            "note: {} folder(s) reached again through a link were not walked again:\n{}{}",
            folders.len(),
            listed.join("\n"),
            if more > 0 { format!("\n  and {more} more") } else { String::new() }
        )
    })
}

/// Refuses two outputs that name one file, existing or not: the second write would replace the
/// first.
pub fn refuse_one_file(flag: &str, output: &Path, other: &Path) -> Result<(), Failure> {
    let absolute = |p: &Path| std::path::absolute(p).map(|a| a.components().collect::<PathBuf>());
    let same_path = matches!((absolute(output), absolute(other)), (Ok(a), Ok(b)) if a == b);
    if same_path || same_file(output, other) {
        return Err(Failure::input(format!(
            "{flag} {}: is also the output {}; give each output its own file",
            shown(output),
            shown(other)
        )));
    }
    Ok(())
}

/// Whether two paths name one existing file. By `stat`, not by opening them as the `same-file`
/// crate does: opening a FIFO would block until someone writes to it.
#[cfg(unix)]
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(a), Ok(b)) => (a.dev(), a.ino()) == (b.dev(), b.ino()),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(a: &Path, b: &Path) -> bool {
    matches!((std::fs::canonicalize(a), std::fs::canonicalize(b)), (Ok(a), Ok(b)) if a == b)
}

/// Refuses `-` (standard output) for `flag` where a command needs a file, saying why.
pub fn refuse_stdout(flag: &str, output: &Path, why: &str) -> Result<(), Failure> {
    if output.as_os_str() == pointlight_fileio::STDOUT {
        Err(Failure::input(format!("{flag} -: {why}")))
    } else {
        Ok(())
    }
}

/// A spinner on stderr drawn with `template` (indicatif's), hidden when `quiet` or when stderr is
/// not a terminal, so that logs and pipes get no progress lines.
pub fn spinner(quiet: bool, template: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new_spinner();
    if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    bar
}

/// An output path as messages name it.
pub fn shown(output: &Path) -> String {
    if output.as_os_str() == pointlight_fileio::STDOUT {
        "standard output".to_string()
    } else {
        output.display().to_string()
    }
}

/// `path` with its file name's format suffix (`format`, such as `.pose3d.json`, else `.json`)
/// replaced by `suffix`: the name of a file made from it, beside it.
pub fn beside(path: &Path, format: &str, suffix: &str) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let stem = name.strip_suffix(format).or_else(|| name.strip_suffix(".json")).unwrap_or(&name);
    path.with_file_name(format!("{stem}{suffix}"))
}

/// `path` as one shell word: as it is when it holds only characters no shell treats specially,
/// else in single quotes (a quote inside written `'\''`), so a printed command can be pasted.
pub fn shell_word(path: &Path) -> String {
    // A word that starts with '-' would be read as a flag.
    let text = match path.to_string_lossy() {
        text if text.starts_with('-') && text != "-" => format!("./{text}").into(),
        text => text,
    };
    let plain = |c: char| c.is_ascii_alphanumeric() || "_-./:@%+=,".contains(c);
    if !text.is_empty() && text.chars().all(plain) {
        text.into_owned()
    } else {
        format!("'{}'", text.replace('\'', "'\\''"))
    }
}

/// Has the signal handlers remove the temporary files of an interrupted write; a binary calls it first.
pub fn clean_up_on_signals(program: &str) {
    if let Err(e) = pointlight_fileio::remove_temp_files_on_signals() {
        eprintln!("{program}: warning: an interrupted run may leave temporary files: {e}");
    }
}

/// `text` with every control character but newline and tab escaped (`\u{1b}` for ESC): a file or
/// zip member name that holds a terminal's escape sequences is shown, not obeyed.
pub fn for_terminal(text: &str) -> std::borrow::Cow<'_, str> {
    let escaped = |c: char| c.is_control() && c != '\n' && c != '\t';
    if !text.chars().any(escaped) {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 16);
    for c in text.chars() {
        if escaped(c) {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    std::borrow::Cow::Owned(out)
}

/// Runs a command body, prints its error and exits with its code.
pub fn exit_with(result: Result<(), Failure>, program: &str) -> ! {
    match result {
        Ok(()) => std::process::exit(0),
        Err(failure) if failure.code == 0 => std::process::exit(0),
        Err(failure) => {
            eprintln!("{program}: error: {}", for_terminal(&failure.message));
            std::process::exit(failure.code)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{for_terminal, shell_word, Failure};

    #[test]
    fn escape_sequences_in_names_are_shown_not_obeyed() {
        let name = "dump.zip:\u{1b}]0;pwned\u{7}\u{1b}[2J.bvh:3: bad\nnext line\tend";
        assert_eq!(for_terminal(name), "dump.zip:\\u{1b}]0;pwned\\u{7}\\u{1b}[2J.bvh:3: bad\nnext line\tend");
        assert!(matches!(for_terminal("plain"), std::borrow::Cow::Borrowed(_)));
    }
    use pointlight_skeleton::{InputError, InputErrorKind};
    use std::path::Path;

    #[test]
    fn every_kind_of_bad_input_exits_2_with_its_message() {
        use InputErrorKind::*;
        for kind in [Parameter, Value, Syntax, Version, Io] {
            let failure = Failure::from(InputError::new(kind, "bad").in_file("a.json", Some(3)));
            assert_eq!((failure.code, failure.message.as_str()), (2, "a.json, frame 3: bad"), "{kind:?}");
        }
    }

    #[test]
    fn shell_words_are_quoted_only_when_a_shell_would_split_or_expand_them() {
        assert_eq!(shell_word(Path::new("out/walk.pose3d.json")), "out/walk.pose3d.json");
        assert_eq!(shell_word(Path::new("my walk.json")), "'my walk.json'");
        assert_eq!(shell_word(Path::new("it's")), "'it'\\''s'");
        // Not taken for a flag: a path from the current folder.
        assert_eq!(shell_word(Path::new("-dash.json")), "./-dash.json");
        assert_eq!(shell_word(Path::new("-my walk.json")), "'./-my walk.json'");
        for special in ["$HOME", "a*b", "~x", "a;b", "a`b`", "x\ny", "a\\b", ""] {
            let word = shell_word(Path::new(special));
            assert!(word.starts_with('\'') && word.ends_with('\''), "{special:?} -> {word}");
        }
    }
}
