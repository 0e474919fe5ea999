//! "Did you mean ...?": the one rule for suggesting a known name in place
//! of an unknown one, used by the checker and the scene loader.
//!
//! Its cost is bounded whatever the input: names longer than
//! [`SUGGEST_MAX_LEN`] bytes are never compared (the edit distance is
//! quadratic in length), candidates whose length differs too much are
//! skipped before any distance is computed, and at most
//! [`SUGGEST_MAX_CANDIDATES`] candidates are looked at.

/// Names longer than this (in bytes) get no suggestion.
pub const SUGGEST_MAX_LEN: usize = 64;
/// At most this many candidates are compared for one suggestion.
pub const SUGGEST_MAX_CANDIDATES: usize = 4096;

/// The candidate closest to `name`, if one is close enough: an edit
/// distance of at most max(2, len/3), or a Jaro-Winkler similarity above
/// 0.88. Ties go to the first candidate.
pub fn did_you_mean<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    if name.len() > SUGGEST_MAX_LEN {
        return None;
    }
    let slack = 2.max(name.len() / 3);
    let mut best: Option<(f64, &str)> = None;
    for c in candidates.take(SUGGEST_MAX_CANDIDATES) {
        if c == name || c.len() > SUGGEST_MAX_LEN || c.len().abs_diff(name.len()) > 2 * slack {
            continue;
        }
        let score = strsim::jaro_winkler(name, c);
        let close = score > 0.88 || strsim::levenshtein(name, c) <= slack;
        if close && best.is_none_or(|(s, _)| score > s) {
            best = Some((score, c));
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_the_closest_name() {
        let names = ["scale", "color", "octaves"];
        assert_eq!(did_you_mean("scael", names.iter().copied()), Some("scale"));
        assert_eq!(did_you_mean("octave", names.iter().copied()), Some("octaves"));
        assert_eq!(did_you_mean("zzzzzz", names.iter().copied()), None);
    }

    #[test]
    fn long_names_are_not_compared() {
        let long = "a".repeat(100_000);
        let near = format!("{long}b");
        assert_eq!(did_you_mean(&near, [long.as_str()].into_iter()), None);
        assert_eq!(did_you_mean("ab", [long.as_str(), "abc"].into_iter()), Some("abc"));
    }
}
