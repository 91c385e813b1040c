//! People and classes: teacher accounts, classes with their codes, students who joined one, and sessions (a token
//! is stored only as its SHA-256 hash).

use sqlx::Row as _;
use sqlx::any::AnyRow;

use super::{Store, now_ms};

/// A teacher account.
#[derive(Clone, Debug)]
pub struct TeacherRow {
    /// Its id.
    pub id: i64,
    /// The login name.
    pub name: String,
    /// The argon2 hash (PHC string) of the password.
    pub password_hash: String,
}

/// A class.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ClassRow {
    /// Its id.
    pub id: i64,
    /// The code students join with.
    pub code: String,
    /// Its name, e.g. "5B robotics".
    pub name: String,
    /// The teacher who owns it.
    pub teacher_id: i64,
}

/// A student in a class.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StudentRow {
    /// Its id.
    pub id: i64,
    /// The class.
    pub class_id: i64,
    /// The nickname the student chose.
    pub nickname: String,
    /// The recovery PIN (shown to the teacher, who gives it to a student who lost their login).
    pub pin: String,
}

/// Wrong PINs a student may type before its login starts to wait (the last of them starts the wait).
pub const FREE_PIN_TRIES: i64 = 5;

/// The longest a PIN login waits, in ms.
const LONGEST_PIN_LOCK_MS: i64 = 3_600_000;

/// How long the login waits after the `tries`th wrong PIN, in ms (0 before [`FREE_PIN_TRIES`]).
fn pin_lock_ms(tries: i64) -> i64 {
    let over = tries - FREE_PIN_TRIES + 1;
    if over <= 0 { 0 } else { (1000i64 << over.min(12)).min(LONGEST_PIN_LOCK_MS) }
}

/// The statement behind [`Store::take_pin_try`]: the count and the lock it starts set together, guarded by the
/// lock. The waits are spelt out (a `CASE` on the new count) so that SQLite and PostgreSQL read it alike.
fn take_pin_try_sql() -> String {
    let waits: String = (FREE_PIN_TRIES..FREE_PIN_TRIES + 12)
        .map(|tries| format!(" WHEN {tries} THEN $2 + {}", pin_lock_ms(tries)))
        .collect();
    format!(
        "UPDATE students SET failed_logins = failed_logins + 1, locked_until_ms = CASE failed_logins + 1{waits} \
         ELSE (CASE WHEN failed_logins + 1 < {FREE_PIN_TRIES} THEN 0 ELSE $2 + {LONGEST_PIN_LOCK_MS} END) END \
         WHERE id = $1 AND locked_until_ms <= $2 RETURNING failed_logins"
    )
}

/// Who a session belongs to.
#[derive(Clone, Debug)]
pub enum SessionOwner {
    /// A teacher.
    Teacher(TeacherRow),
    /// A student.
    Student(StudentRow),
}

/// A live session.
#[derive(Clone, Debug)]
pub struct SessionRow {
    /// Whose it is.
    pub owner: SessionOwner,
    /// The CSRF token a cookie session must send back on every change.
    pub csrf: String,
}

fn teacher(row: &AnyRow) -> Result<TeacherRow, sqlx::Error> {
    Ok(TeacherRow { id: row.try_get("id")?, name: row.try_get("name")?, password_hash: row.try_get("password_hash")? })
}

fn class(row: &AnyRow) -> Result<ClassRow, sqlx::Error> {
    Ok(ClassRow {
        id: row.try_get("id")?,
        code: row.try_get("code")?,
        name: row.try_get("name")?,
        teacher_id: row.try_get("teacher_id")?,
    })
}

fn student(row: &AnyRow) -> Result<StudentRow, sqlx::Error> {
    Ok(StudentRow {
        id: row.try_get("id")?,
        class_id: row.try_get("class_id")?,
        nickname: row.try_get("nickname")?,
        pin: row.try_get("pin")?,
    })
}

/// Whether `error` is a unique-constraint violation (a taken name or code).
pub fn is_unique_violation(error: &sqlx::Error) -> bool {
    error.as_database_error().is_some_and(|e| e.is_unique_violation())
}

impl Store {
    /// How many teacher accounts there are.
    pub async fn teacher_count(&self) -> Result<i64, sqlx::Error> {
        sqlx::query("SELECT COUNT(*) AS n FROM teachers").fetch_one(self.pool()).await?.try_get("n")
    }

    /// Adds a teacher, or sets the password of an existing one; true when the account is new.
    pub async fn upsert_teacher(&self, name: &str, password_hash: &str) -> Result<bool, sqlx::Error> {
        let updated = sqlx::query("UPDATE teachers SET password_hash = $1 WHERE name = $2")
            .bind(password_hash)
            .bind(name)
            .execute(self.pool())
            .await?
            .rows_affected();
        if updated > 0 {
            // A new password ends every session the old one opened (a teacher who changes it after a leak).
            sqlx::query("DELETE FROM sessions WHERE teacher_id IN (SELECT id FROM teachers WHERE name = $1)")
                .bind(name)
                .execute(self.pool())
                .await?;
            return Ok(false);
        }
        sqlx::query("INSERT INTO teachers (name, password_hash, created_ms) VALUES ($1, $2, $3)")
            .bind(name)
            .bind(password_hash)
            .bind(now_ms())
            .execute(self.pool())
            .await?;
        Ok(true)
    }

    /// The teacher called `name`.
    pub async fn teacher_by_name(&self, name: &str) -> Result<Option<TeacherRow>, sqlx::Error> {
        let row = sqlx::query("SELECT id, name, password_hash FROM teachers WHERE name = $1")
            .bind(name)
            .fetch_optional(self.pool())
            .await?;
        row.as_ref().map(teacher).transpose()
    }

    /// Stores a session for a teacher or a student until `expires_ms`.
    pub async fn create_session(
        &self,
        token_hash: &str,
        owner: (Option<i64>, Option<i64>),
        csrf: &str,
        expires_ms: i64,
    ) -> Result<(), sqlx::Error> {
        sqlx::query(
            "INSERT INTO sessions (token_hash, teacher_id, student_id, csrf, expires_ms) VALUES ($1, $2, $3, $4, $5)",
        )
        .bind(token_hash)
        .bind(owner.0)
        .bind(owner.1)
        .bind(csrf)
        .bind(expires_ms)
        .execute(self.pool())
        .await?;
        Ok(())
    }

    /// The live session with this token hash.
    pub async fn session(&self, token_hash: &str) -> Result<Option<SessionRow>, sqlx::Error> {
        let Some(row) =
            sqlx::query("SELECT teacher_id, student_id, csrf FROM sessions WHERE token_hash = $1 AND expires_ms > $2")
                .bind(token_hash)
                .bind(now_ms())
                .fetch_optional(self.pool())
                .await?
        else {
            return Ok(None);
        };
        let csrf: String = row.try_get("csrf")?;
        let teacher_id: Option<i64> = row.try_get("teacher_id")?;
        let student_id: Option<i64> = row.try_get("student_id")?;
        let owner = match (teacher_id, student_id) {
            (Some(id), _) => {
                let row = sqlx::query("SELECT id, name, password_hash FROM teachers WHERE id = $1")
                    .bind(id)
                    .fetch_one(self.pool())
                    .await?;
                SessionOwner::Teacher(teacher(&row)?)
            }
            (None, Some(id)) => match self.student(id).await? {
                Some(student) => SessionOwner::Student(student),
                None => return Ok(None),
            },
            (None, None) => return Ok(None),
        };
        Ok(Some(SessionRow { owner, csrf }))
    }

    /// Ends a session.
    pub async fn delete_session(&self, token_hash: &str) -> Result<(), sqlx::Error> {
        sqlx::query("DELETE FROM sessions WHERE token_hash = $1").bind(token_hash).execute(self.pool()).await?;
        Ok(())
    }

    /// A new class with `code` (unique; a taken code is a unique violation the caller retries).
    pub async fn create_class(&self, teacher_id: i64, code: &str, name: &str) -> Result<ClassRow, sqlx::Error> {
        let row = sqlx::query(
            "INSERT INTO classes (code, name, teacher_id, created_ms) VALUES ($1, $2, $3, $4) RETURNING id, code, name, teacher_id",
        )
        .bind(code)
        .bind(name)
        .bind(teacher_id)
        .bind(now_ms())
        .fetch_one(self.pool())
        .await?;
        class(&row)
    }

    /// The class with `code`.
    pub async fn class_by_code(&self, code: &str) -> Result<Option<ClassRow>, sqlx::Error> {
        let row = sqlx::query("SELECT id, code, name, teacher_id FROM classes WHERE code = $1")
            .bind(code)
            .fetch_optional(self.pool())
            .await?;
        row.as_ref().map(class).transpose()
    }

    /// A teacher's classes, oldest first.
    pub async fn classes_of(&self, teacher_id: i64) -> Result<Vec<ClassRow>, sqlx::Error> {
        let rows = sqlx::query("SELECT id, code, name, teacher_id FROM classes WHERE teacher_id = $1 ORDER BY id")
            .bind(teacher_id)
            .fetch_all(self.pool())
            .await?;
        rows.iter().map(class).collect()
    }

    /// A new student in a class (a taken nickname is a unique violation).
    pub async fn add_student(&self, class_id: i64, nickname: &str, pin: &str) -> Result<StudentRow, sqlx::Error> {
        let row = sqlx::query(
            "INSERT INTO students (class_id, nickname, pin, created_ms) VALUES ($1, $2, $3, $4) RETURNING id, class_id, nickname, pin",
        )
        .bind(class_id)
        .bind(nickname)
        .bind(pin)
        .bind(now_ms())
        .fetch_one(self.pool())
        .await?;
        student(&row)
    }

    /// The student with `id`.
    pub async fn student(&self, id: i64) -> Result<Option<StudentRow>, sqlx::Error> {
        let row = sqlx::query("SELECT id, class_id, nickname, pin FROM students WHERE id = $1")
            .bind(id)
            .fetch_optional(self.pool())
            .await?;
        row.as_ref().map(student).transpose()
    }

    /// The student called `nickname` in a class.
    pub async fn student_by_nickname(&self, class_id: i64, nickname: &str) -> Result<Option<StudentRow>, sqlx::Error> {
        let row = sqlx::query("SELECT id, class_id, nickname, pin FROM students WHERE class_id = $1 AND nickname = $2")
            .bind(class_id)
            .bind(nickname)
            .fetch_optional(self.pool())
            .await?;
        row.as_ref().map(student).transpose()
    }

    /// The students of a class, by nickname.
    pub async fn students_of(&self, class_id: i64) -> Result<Vec<StudentRow>, sqlx::Error> {
        let rows =
            sqlx::query("SELECT id, class_id, nickname, pin FROM students WHERE class_id = $1 ORDER BY nickname")
                .bind(class_id)
                .fetch_all(self.pool())
                .await?;
        rows.iter().map(student).collect()
    }

    /// Gives a student a new recovery PIN.
    /// A new PIN ends the student's sessions (whoever learnt the old PIN is logged out) and clears its lock.
    pub async fn set_pin(&self, student_id: i64, pin: &str) -> Result<(), sqlx::Error> {
        let mut tx = self.pool().begin().await?;
        sqlx::query("UPDATE students SET pin = $1, failed_logins = 0, locked_until_ms = 0 WHERE id = $2")
            .bind(pin)
            .bind(student_id)
            .execute(&mut *tx)
            .await?;
        sqlx::query("DELETE FROM sessions WHERE student_id = $1").bind(student_id).execute(&mut *tx).await?;
        tx.commit().await
    }

    /// Until when (ms) the student's PIN login is locked; 0 when it is not.
    pub async fn pin_locked_until(&self, student_id: i64) -> Result<i64, sqlx::Error> {
        sqlx::query("SELECT locked_until_ms FROM students WHERE id = $1")
            .bind(student_id)
            .fetch_one(self.pool())
            .await?
            .try_get("locked_until_ms")
    }

    /// Takes one PIN try for the student, or `false` while its login is locked. The try is counted as wrong
    /// before the PIN is compared, and the [`FREE_PIN_TRIES`]th try (and each after it) locks the login for a time
    /// that doubles with each (2 s, 4 s, … up to an hour: a 6-digit PIN then takes years to guess), all in one
    /// statement: a burst of tries sent at once gets [`FREE_PIN_TRIES`] compared, not as many as arrive before
    /// the first is counted. A right PIN then clears the count ([`Store::right_pin`]).
    pub async fn take_pin_try(&self, student_id: i64, now_ms: i64) -> Result<bool, sqlx::Error> {
        static SQL: std::sync::LazyLock<String> = std::sync::LazyLock::new(take_pin_try_sql);
        let taken = sqlx::query(SQL.as_str()).bind(student_id).bind(now_ms).fetch_optional(self.pool()).await?;
        Ok(taken.is_some())
    }

    /// A right PIN: the count starts again.
    pub async fn right_pin(&self, student_id: i64) -> Result<(), sqlx::Error> {
        sqlx::query("UPDATE students SET failed_logins = 0, locked_until_ms = 0 WHERE id = $1")
            .bind(student_id)
            .execute(self.pool())
            .await?;
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::{FREE_PIN_TRIES, pin_lock_ms};

    /// Issue 20: the lock was read, then the try compared, then counted: a burst sent at once was compared in full
    /// before the first wrong PIN locked the login. Now a try is taken and counted in one statement.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_burst_of_pin_tries_gets_only_the_free_tries_compared() {
        let (store, student, dir) = super::super::scratch_store("pins").await;
        let now = 1_000_000;
        let mut burst = tokio::task::JoinSet::new();
        for _ in 0..60 {
            let store = store.clone();
            burst.spawn(async move { store.take_pin_try(student.id, now).await.unwrap() });
        }
        let tries = burst.join_all().await;
        assert_eq!(tries.iter().filter(|t| **t).count() as i64, FREE_PIN_TRIES, "{tries:?}");
        assert_eq!(store.pin_locked_until(student.id).await.unwrap(), now + 2000);
        // Still locked a moment before the wait ends; the next try after it waits twice as long.
        assert!(!store.take_pin_try(student.id, now + 1999).await.unwrap());
        assert!(store.take_pin_try(student.id, now + 2000).await.unwrap());
        assert_eq!(store.pin_locked_until(student.id).await.unwrap(), now + 2000 + 4000);
        // A right PIN starts the count again.
        store.right_pin(student.id).await.unwrap();
        assert!(store.take_pin_try(student.id, now + 2001).await.unwrap());
        assert_eq!(store.pin_locked_until(student.id).await.unwrap(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn pin_waits_double_up_to_an_hour() {
        let waits: Vec<i64> = (1..=20).map(pin_lock_ms).collect();
        assert_eq!(&waits[..6], [0, 0, 0, 0, 2000, 4000]);
        assert_eq!(waits[14], 2_048_000);
        assert!(waits[15..].iter().all(|w| *w == 3_600_000), "{waits:?}");
    }
}
