//! Bounded fuzzing for the tests of the readers of teachers' and students' input (expressions, JSON, Python):
//! texts made of random runs of pieces, from a fixed generator, so a failure is the same on every run.

/// `count` texts, each of up to `max_pieces` of `pieces` picked by an xorshift generator seeded from the text's
/// number and `mix`.
pub(crate) fn random_texts(pieces: &[&str], count: u64, max_pieces: u64, mix: u64) -> Vec<String> {
    (0..count)
        .map(|seed| {
            let mut state = seed.wrapping_mul(mix) | 1;
            let mut text = String::new();
            for _ in 0..(state % max_pieces) {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                text.push_str(pieces[(state % pieces.len() as u64) as usize]);
            }
            text
        })
        .collect()
}
