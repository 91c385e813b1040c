//! Dance moves for Python programs: `spin`, `arc` and `shake`, written in
//! Python on top of `motors`, `wait_beats` and `stop` so students can read
//! (and copy and change) them — `docs/robot-api.md` shows this code. They are
//! put before a program that uses one; error lines still count in the
//! student's program.

/// The helpers, as students read them.
pub const MOVES_PY: &str = "\
def spin(beats=1, speed=50):
    motors(-speed, speed)
    wait_beats(beats)
    stop()
def arc(beats=1, speed=50, turn=30):
    motors(speed - turn, speed + turn)
    wait_beats(beats)
    stop()
def shake(beats=1, speed=40):
    for _ in range(int(beats * 2)):
        motors(-speed, speed)
        wait_beats(0.25)
        motors(speed, -speed)
        wait_beats(0.25)
    stop()
";

/// Names of the helpers.
pub const MOVE_NAMES: &[&str] = &["spin", "arc", "shake"];

/// The program with the helpers before it when it calls one, and how many lines they take.
pub(crate) fn with_moves(source: &str) -> (String, u32) {
    let uses_a_move = MOVE_NAMES.iter().any(|name| source.contains(&format!("{name}(")));
    if !uses_a_move {
        return (source.to_owned(), 0);
    }
    (format!("{MOVES_PY}{source}"), MOVES_PY.lines().count() as u32)
}
