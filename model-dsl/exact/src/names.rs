//! Names, not numbers: the one typo suggestion of every message in sprung ("did you
//! mean"), shared by the language and the numeric crates, which do not depend on it.
//! Scores are `strsim`'s Jaro-Winkler similarity and Damerau-Levenshtein distance.

/// The candidate closest to `name`, when it is close enough to be a likely typo.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let lower = name.to_lowercase();
    let mut best: Option<(f64, &str)> = None;
    for c in candidates {
        if c == name {
            continue;
        }
        let score = if c.to_lowercase() == lower {
            1.0
        } else {
            strsim::jaro_winkler(name, c)
        };
        // One edit is a likely typo in a name of three letters or more; in shorter
        // names it would match almost anything.
        let close = score >= 0.8
            || (name.chars().count() >= 3
                && strsim::damerau_levenshtein(name, c) <= 1.max(name.len() / 4));
        if close && best.is_none_or(|(s, _)| score > s) {
            best = Some((score, c));
        }
    }
    best.map(|(_, c)| c)
}
