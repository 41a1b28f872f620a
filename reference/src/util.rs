//! Small helpers shared by the validation code.

/// Levenshtein distance between two strings (for "did you mean" hints).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cost = usize::from(ca != cb);
            cur[j + 1] = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The candidate closest to `word`, if any is reasonably close.
pub fn closest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| (edit_distance(word, c), c))
        .filter(|(d, c)| *d <= (c.len().max(word.len()) / 2).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// The pooled copy of `value`: equal values share one allocation, which lives
/// for the rest of the process (drive cycles and user tables: a few kB each,
/// a process loads a handful), so they can be `&'static` and compared by
/// address.
pub(crate) fn intern<T: PartialEq + Send + Sync + 'static>(
    pool: &std::sync::Mutex<Vec<&'static T>>,
    value: T,
) -> &'static T {
    let mut pool = pool.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(c) = pool.iter().find(|c| ***c == value) {
        return c;
    }
    let c: &'static T = Box::leak(Box::new(value));
    pool.push(c);
    c
}
