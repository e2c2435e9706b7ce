//! "Did you mean …?" suggestions: the closest candidate by optimal-string-alignment distance
//! (Levenshtein plus adjacent transpositions), if it is close enough to be a plausible typo.

/// Optimal string alignment distance between `a` and `b` (characters, case-sensitive).
pub fn distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let (n, m) = (a.len(), b.len());
    // Three rolling rows: i-2, i-1, i.
    let mut prev2 = vec![0usize; m + 1];
    let mut prev: Vec<usize> = (0..=m).collect();
    let mut cur = vec![0usize; m + 1];
    for i in 1..=n {
        cur[0] = i;
        for j in 1..=m {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut d = (prev[j] + 1).min(cur[j - 1] + 1).min(prev[j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d = d.min(prev2[j - 2] + 1);
            }
            cur[j] = d;
        }
        std::mem::swap(&mut prev2, &mut prev);
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[m]
}

/// The candidate closest to `word`, if within a third of the word's length (at least 1, at most 3).
/// Ties go to the earlier candidate, so results are deterministic.
pub fn closest<'c, I>(word: &str, candidates: I) -> Option<&'c str>
where
    I: IntoIterator<Item = &'c str>,
{
    let limit = (word.chars().count() / 3).clamp(1, 3);
    let lower = word.to_lowercase();
    let mut best: Option<(usize, &'c str)> = None;
    for c in candidates {
        if c == word {
            continue;
        }
        let d = distance(&lower, &c.to_lowercase());
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(distance("walk", "walk"), 0);
        assert_eq!(distance("wlak", "walk"), 1, "transposition counts once");
        assert_eq!(distance("natrual", "natural"), 1);
        assert_eq!(distance("", "abc"), 3);
        assert_eq!(distance("kitten", "sitting"), 3);
    }

    #[test]
    fn closest_respects_the_limit_and_ties() {
        assert_eq!(closest("wlak", ["stand", "walk", "turn"]), Some("walk"));
        assert_eq!(closest("xyz", ["stand", "walk"]), None);
        assert_eq!(closest("step_lenght", ["step_length", "step_width"]), Some("step_length"));
        assert_eq!(closest("ab", ["ac", "ad"]), Some("ac"));
    }
}
