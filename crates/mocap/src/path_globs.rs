//! A set of path globs, naming a subset of a dump's files (e.g. the rigs whose joints sit where
//! a person clicks, for the bone-length statistics).

use crate::frame_rates::compile;
use globset::GlobMatcher;

/// Globs on paths relative to an input root, matched as [`crate::FrameRates`] matches them.
/// Empty means every file.
#[derive(Clone, Debug, Default)]
pub struct PathGlobs {
    patterns: Vec<String>,
    matchers: Vec<GlobMatcher>,
}

impl PathGlobs {
    /// Checks every glob.
    pub fn new(patterns: Vec<String>) -> Result<PathGlobs, String> {
        let matchers = patterns.iter().map(|p| compile(p)).collect::<Result<_, _>>()?;
        Ok(PathGlobs { patterns, matchers })
    }

    /// Whether `relative` is in the set: it matches a glob, or there are none.
    pub fn contains(&self, relative: &str) -> bool {
        self.matchers.is_empty() || self.matchers.iter().any(|m| m.is_match(relative))
    }

    /// The globs, as given.
    pub fn patterns(&self) -> &[String] {
        &self.patterns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_means_every_file_and_star_stays_in_its_folder() {
        assert!(PathGlobs::default().contains("any/file.bvh"));
        let globs = PathGlobs::new(vec!["cmu-cc-bvh/**".into(), "asf-amc/*/*.amc".into()]).unwrap();
        assert!(globs.contains("cmu-cc-bvh/002/002_01.bvh"));
        assert!(globs.contains("asf-amc/cmu-vicon-walk/walk_01.amc"));
        assert!(!globs.contains("asf-amc/x/y/walk_01.amc"));
        assert!(!globs.contains("cmu-daz-bvh/salsa/salsa-01.bvh"));
        assert!(PathGlobs::new(vec!["a/[".into()]).unwrap_err().contains("a/["));
    }
}
