//! Frame rates by path pattern, for dumps whose headers lie (the cgspeed salsa BVH say 120 fps
//! and are 60). One rule a line, `<glob> <fps>`; `#` starts a comment.

use crate::MocapError;
use globset::{GlobBuilder, GlobMatcher};
use pointlight_fileio::input::{read_text, Content};
use pointlight_skeleton::ranges::FPS;
use std::path::Path;

/// Files whose path (relative to the input root, `/`-separated) matches `pattern` are `fps`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameRateRule {
    /// A glob on the relative path.
    pub pattern: String,
    /// Frames per second of the matching files.
    pub fps: f64,
}

/// Frame-rate rules; the first whose glob matches a file wins. In a glob `*` stays within one
/// folder and `**` crosses folders. Serialised as its rules (so a model file can record them).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "Vec<FrameRateRule>", into = "Vec<FrameRateRule>")]
pub struct FrameRates {
    rules: Vec<FrameRateRule>,
    /// The compiled globs of `rules`, in order.
    matchers: Vec<GlobMatcher>,
}

impl PartialEq for FrameRates {
    fn eq(&self, other: &FrameRates) -> bool {
        self.rules == other.rules
    }
}

impl FrameRates {
    /// Checks every glob and frame rate.
    pub fn new(rules: Vec<FrameRateRule>) -> Result<FrameRates, String> {
        if rules.len() > MAX_RULES {
            return Err(format!("{} frame-rate rules, more than {MAX_RULES}", rules.len()));
        }
        let matchers = rules
            .iter()
            .map(|rule| {
                check_fps(rule.fps)?;
                compile(&rule.pattern)
            })
            .collect::<Result<_, _>>()?;
        Ok(FrameRates { rules, matchers })
    }

    /// Parses the text of a rules file; errors name `path` and the line.
    pub fn parse(text: &str, path: &Path) -> Result<FrameRates, MocapError> {
        let mut rules = Vec::new();
        let mut matchers = Vec::new();
        // A byte-order mark is read past, as the JSON readers do: it would hide the first rule.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        for (index, line) in text.lines().enumerate() {
            let at = |error: MocapError| error.at_line(path, Some(index + 1));
            let err = |message: String| at(MocapError::syntax(message));
            if rules.len() == MAX_RULES && !line.split('#').next().unwrap_or_default().trim().is_empty() {
                return Err(at(MocapError::value(format!("more than {MAX_RULES} rules"))));
            }
            let content = line.split('#').next().unwrap_or_default();
            // Invisible in an editor, it would become part of the glob and match nothing.
            if content.contains('\u{feff}') {
                return Err(err("a byte-order mark (U+FEFF) inside the file: save it as plain UTF-8".into()));
            }
            let words: Vec<&str> = content.split_whitespace().collect();
            let (pattern, fps) = match words.as_slice() {
                [] => continue,
                [pattern, fps] => (*pattern, *fps),
                [_] => return Err(err("expected `<glob> <fps>`, found no frame rate".into())),
                [.., last] if parse_fps(last).is_ok() => {
                    let glob = words[..words.len() - 1].join(" ");
                    return Err(err(format!(
                        "the glob {glob:?} holds a space: write it with ? for the space ({:?})",
                        glob.replace(' ', "?")
                    )));
                }
                [_, _, extra, ..] => {
                    return Err(err(format!("expected `<glob> <fps>`, found more after the frame rate: {extra:?}")))
                }
            };
            matchers.push(compile(pattern).map_err(err)?);
            let fps = parse_fps(fps).map_err(|m| at(MocapError::value(m)))?;
            rules.push(FrameRateRule { pattern: pattern.to_string(), fps });
        }
        Ok(FrameRates { rules, matchers })
    }

    /// Reads and parses a rules file.
    pub fn read(path: &Path) -> Result<FrameRates, MocapError> {
        let text = read_text(path, Content::Text).map_err(|e| MocapError::read(&e).at_line(path, None))?;
        FrameRates::parse(&text, path)
    }

    /// The frame rate of the first rule matching `relative` (a `/`-separated path under the root).
    pub fn fps_for(&self, relative: &str) -> Option<f64> {
        let index = self.matchers.iter().position(|m| m.is_match(relative))?;
        Some(self.rules[index].fps)
    }

    /// The rules, in file order (the first that matches applies).
    pub fn rules(&self) -> &[FrameRateRule] {
        &self.rules
    }
}

impl TryFrom<Vec<FrameRateRule>> for FrameRates {
    type Error = String;
    fn try_from(rules: Vec<FrameRateRule>) -> Result<FrameRates, String> {
        FrameRates::new(rules)
    }
}

impl From<FrameRates> for Vec<FrameRateRule> {
    fn from(rates: FrameRates) -> Vec<FrameRateRule> {
        rates.rules
    }
}

/// The longest glob accepted, in bytes, and the deepest nesting of `{...}` alternatives: globset
/// turns a glob into a regex, and 500 nested braces make it panic, not fail.
pub const MAX_GLOB_LEN: usize = 1024;
/// See [`MAX_GLOB_LEN`].
pub const MAX_GLOB_NESTING: usize = 8;
/// The most frame-rate rules a file may hold (each is a compiled regex).
pub const MAX_RULES: usize = 1_000;

/// A glob on `/`-separated relative paths: `*` stays within one folder, `**` crosses folders.
pub(crate) fn compile(pattern: &str) -> Result<GlobMatcher, String> {
    let shown = || {
        let clipped: String = pattern.chars().take(60).collect();
        if clipped.len() < pattern.len() {
            format!("{clipped:?}...")
        } else {
            format!("{clipped:?}")
        }
    };
    if pattern.len() > MAX_GLOB_LEN {
        return Err(format!("glob {} is {} bytes long, more than {MAX_GLOB_LEN}", shown(), pattern.len()));
    }
    let mut depth = 0usize;
    for c in pattern.chars() {
        match c {
            '{' => depth += 1,
            '}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        if depth > MAX_GLOB_NESTING {
            return Err(format!("glob {} nests {{...}} deeper than {MAX_GLOB_NESTING}", shown()));
        }
    }
    let glob =
        GlobBuilder::new(pattern).literal_separator(true).build().map_err(|e| format!("bad glob {}: {e}", shown()))?;
    // A regex that still fails to compile inside globset panics there; it becomes an error here.
    std::panic::catch_unwind(|| glob.compile_matcher()).map_err(|_| format!("bad glob {}: too complex", shown()))
}

/// A frame rate must be within [`FPS`].
pub(crate) fn check_fps(fps: f64) -> Result<f64, String> {
    FPS.check(fps).map_err(|m| format!("a frame rate {m}"))
}

/// Parses an `--fps` value or a rule's frame rate.
pub fn parse_fps(s: &str) -> Result<f64, String> {
    FPS.parse(s).map_err(|m| format!("a frame rate: {m}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PathGlobs;

    fn parse(text: &str) -> Result<FrameRates, MocapError> {
        FrameRates::parse(text, Path::new("rates.txt"))
    }

    #[test]
    fn the_first_matching_rule_wins_and_star_stays_in_its_folder() {
        let rates =
            parse("# salsa lies\n\ncmu-daz-bvh/salsa/*.bvh 60   # says 120\n**/*.bvh 120\n  *.amc\t30\n").unwrap();
        assert_eq!(rates.rules().len(), 3);
        assert_eq!(rates.rules()[0], FrameRateRule { pattern: "cmu-daz-bvh/salsa/*.bvh".into(), fps: 60.0 });
        assert_eq!(rates.fps_for("cmu-daz-bvh/salsa/salsa_01.bvh"), Some(60.0));
        assert_eq!(rates.fps_for("cmu-daz-bvh/salsa/deeper/x.bvh"), Some(120.0), "* does not cross /");
        assert_eq!(rates.fps_for("008/08_01.bvh"), Some(120.0));
        assert_eq!(rates.fps_for("walk_01.amc"), Some(30.0));
        assert_eq!(rates.fps_for("asf-amc/walk_01.amc"), None);
        assert_eq!(FrameRates::default().fps_for("a.bvh"), None);
        // Serialised as its rules, and read back to the same matchers.
        let json = serde_json::to_string(&rates).unwrap();
        let back: FrameRates = serde_json::from_str(&json).unwrap();
        assert_eq!(back, rates);
        assert_eq!(back.fps_for("cmu-daz-bvh/salsa/salsa_01.bvh"), Some(60.0));
        assert!(serde_json::from_str::<FrameRates>(r#"[{"pattern": "a[", "fps": 60}]"#).is_err());
    }

    #[test]
    fn bad_rules_are_errors_naming_the_line() {
        for (text, line, fragment) in [
            ("a.bvh 60\nsalsa/[.bvh 60\n", 2, "bad glob"),
            ("\n# x\nb.bvh sixty\n", 3, "\"sixty\" is not a number"),
            ("b.bvh NaN\n", 1, "must be 0.1 to 10000 fps, got NaN"),
            ("b.bvh 0\n", 1, "must be 0.1 to 10000 fps, got 0.0"),
            ("b.bvh -30\n", 1, "must be 0.1 to 10000 fps"),
            ("b.bvh inf\n", 1, "got inf"),
            ("b.bvh 5e-324\n", 1, "got 5e-324"),
            ("b.bvh 1e308\n", 1, "got 1e308"),
            ("a.bvh 60\nb.bvh 60 fps\n", 2, "more after the frame rate: \"fps\""),
            ("b.bvh\n", 1, "no frame rate"),
            (
                "sub/a 01.bvh 60\n",
                1,
                "the glob \"sub/a 01.bvh\" holds a space: write it with ? for the space (\"sub/a?01.bvh\")",
            ),
            ("a.bvh 60\n\u{feff}b.bvh 60\n", 2, "a byte-order mark (U+FEFF) inside the file"),
        ] {
            let e = parse(text).unwrap_err();
            assert_eq!(e.line, Some(line), "{text:?}: {e}");
            assert!(e.to_string().starts_with(&format!("rates.txt:{line}: ")), "{e}");
            assert!(e.message.contains(fragment), "{text:?}: {e}");
        }
        assert!(FrameRates::read(Path::new("/nonexistent/rates.txt")).unwrap_err().to_string().contains("rates.txt"));
        assert_eq!(parse_fps(" 59.94 "), Ok(59.94));
        assert!(parse_fps("0").is_err());
    }

    #[test]
    fn hostile_globs_and_rule_counts_are_errors_and_a_bom_is_read_past() {
        // 500 nested braces made globset panic ("regex compilation shouldn't fail").
        let nested = format!("{}a{} 60\n", "{".repeat(500), "}".repeat(500));
        let e = parse(&nested).unwrap_err();
        assert!(e.message.contains("nests {...} deeper than 8") && e.line == Some(1), "{e}");
        assert!(PathGlobs::new(vec![format!("{}x{}", "{a,".repeat(20), "}".repeat(20))]).is_err());
        let long = format!("{} 60\n", "a".repeat(MAX_GLOB_LEN + 1));
        assert!(parse(&long).unwrap_err().message.contains("bytes long"));
        let many = "x.bvh 60\n".repeat(MAX_RULES + 1);
        let e = parse(&many).unwrap_err();
        assert_eq!(e.line, Some(MAX_RULES + 1), "{e}");
        assert!(e.message.contains("more than 1000 rules"), "{e}");
        let with_bom = parse("\u{feff}salsa/*.bvh 60\n").unwrap();
        assert_eq!(with_bom.fps_for("salsa/a.bvh"), Some(60.0), "the first rule is not hidden by a BOM");
    }
}
