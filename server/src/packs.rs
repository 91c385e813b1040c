//! Lessons from two places: the built-in packs, and packs a teacher publishes to a class (their own lessons, in the
//! lesson-pack format). A published pack is checked on the way in as `arena lessons check` checks it (the format,
//! field by field, then the rules no schema can say); its students see it beside the built-in packs, hand in its
//! lessons, and the workers grade them with it.

use std::borrow::Cow;

use lessons::LessonPack;

use crate::store::Store;

/// The largest pack accepted, in bytes of JSON.
pub const PACK_BYTES: usize = 256 * 1024;

/// Whose published packs count besides the built-in ones.
#[derive(Clone, Copy, Debug)]
pub enum Owner {
    /// The class of this student.
    Student(i64),
    /// This class.
    Class(i64),
}

/// Checks a pack a teacher publishes: it parses (a wrong or unknown field is named with its path), passes the
/// static checks, and does not take a built-in pack's id. Every problem, for the teacher to fix at once.
pub fn check(text: &str) -> Result<LessonPack, Vec<String>> {
    if text.len() > PACK_BYTES {
        return Err(vec![format!("the pack is {} KiB; at most {} KiB", text.len() / 1024, PACK_BYTES / 1024)]);
    }
    let pack = lessons::parse_pack("the pack", text).map_err(|e| vec![e.to_string()])?;
    let mut problems: Vec<String> = lessons::verify::static_problems(&pack).iter().map(ToString::to_string).collect();
    if lessons::builtin_packs().iter().any(|p| p.id == pack.id) {
        problems.push(format!("id: '{}' is a built-in pack; give yours an id of its own", pack.id));
    }
    if problems.is_empty() { Ok(pack) } else { Err(problems) }
}

/// The pack holding lesson `id` (`PACK#LESSON`): a built-in pack, or one published to `owner`'s class. `Ok(Err)`
/// with a message for the student when there is no such lesson.
pub async fn find(
    store: &Store,
    owner: Owner,
    id: &str,
) -> Result<Result<Cow<'static, LessonPack>, String>, sqlx::Error> {
    let builtin = match lessons::find(lessons::builtin_packs(), id) {
        Ok((pack, _)) => return Ok(Ok(Cow::Borrowed(pack))),
        Err(message) => message,
    };
    let Some((pack_id, _)) = lessons::split_id(id) else { return Ok(Err(builtin)) };
    let published = match owner {
        Owner::Student(student) => store.pack_of_student(student, pack_id).await?,
        Owner::Class(class) => store.class_pack(class, pack_id).await?,
    };
    let Some(text) = published else { return Ok(Err(builtin)) };
    let pack = match lessons::parse_pack(pack_id, &text) {
        Ok(pack) => pack,
        Err(e) => return Ok(Err(format!("the class's pack {pack_id} cannot be read: {e}"))),
    };
    Ok(match lessons::find(std::slice::from_ref(&pack), id) {
        Ok(_) => Ok(Cow::Owned(pack)),
        Err(message) => Err(message),
    })
}
