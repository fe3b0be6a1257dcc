//! "Did you mean": the closest candidate by edit distance, if close enough
//! to be a plausible typo (strsim's Damerau–Levenshtein, case-insensitive).

/// The candidate nearest to `word`, when at most a third of its letters
/// (and at least one) would need to change.
pub fn did_you_mean<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let w = word.to_ascii_uppercase();
    let limit = (w.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .map(|c| (strsim::damerau_levenshtein(&w, &c.to_ascii_uppercase()), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::did_you_mean;

    #[test]
    fn near_misses_are_suggested() {
        let c = ["MOVEJ", "MOVEL", "DELAY", "DEPART"];
        assert_eq!(did_you_mean("movj", c), Some("MOVEJ"));
        assert_eq!(did_you_mean("DELYA", c), Some("DELAY"));
        assert_eq!(did_you_mean("XYZZY", c), None);
    }
}
