//! Lesson packs published to a class: stored as the JSON the teacher sent (checked before it gets here), one per
//! pack id and class; publishing the same id again replaces it.

use sqlx::Row as _;

use super::{Store, now_ms};

impl Store {
    /// Publishes (or replaces) pack `pack_id` with JSON `pack` to class `class_id`; true when it replaced one.
    pub async fn publish_pack(&self, class_id: i64, pack_id: &str, pack: &str) -> Result<bool, sqlx::Error> {
        let mut transaction = self.pool().begin().await?;
        let replaced = sqlx::query("DELETE FROM class_packs WHERE class_id = $1 AND pack_id = $2")
            .bind(class_id)
            .bind(pack_id)
            .execute(&mut *transaction)
            .await?
            .rows_affected()
            > 0;
        sqlx::query("INSERT INTO class_packs (class_id, pack_id, pack, published_ms) VALUES ($1, $2, $3, $4)")
            .bind(class_id)
            .bind(pack_id)
            .bind(pack)
            .bind(now_ms())
            .execute(&mut *transaction)
            .await?;
        transaction.commit().await?;
        Ok(replaced)
    }

    /// Takes pack `pack_id` off class `class_id`; false when it was not published there.
    pub async fn unpublish_pack(&self, class_id: i64, pack_id: &str) -> Result<bool, sqlx::Error> {
        let done = sqlx::query("DELETE FROM class_packs WHERE class_id = $1 AND pack_id = $2")
            .bind(class_id)
            .bind(pack_id)
            .execute(self.pool())
            .await?;
        Ok(done.rows_affected() > 0)
    }

    /// The JSON of every pack published to class `class_id`, in the order they were published.
    pub async fn class_packs(&self, class_id: i64) -> Result<Vec<String>, sqlx::Error> {
        let rows = sqlx::query("SELECT pack FROM class_packs WHERE class_id = $1 ORDER BY published_ms, pack_id")
            .bind(class_id)
            .fetch_all(self.pool())
            .await?;
        rows.iter().map(|row| row.try_get("pack")).collect()
    }

    /// The JSON of pack `pack_id` as published to class `class_id`.
    pub async fn class_pack(&self, class_id: i64, pack_id: &str) -> Result<Option<String>, sqlx::Error> {
        let row = sqlx::query("SELECT pack FROM class_packs WHERE class_id = $1 AND pack_id = $2")
            .bind(class_id)
            .bind(pack_id)
            .fetch_optional(self.pool())
            .await?;
        row.map(|row| row.try_get("pack")).transpose()
    }

    /// The JSON of pack `pack_id` as published to the class of student `student_id`.
    pub async fn pack_of_student(&self, student_id: i64, pack_id: &str) -> Result<Option<String>, sqlx::Error> {
        let row = sqlx::query(
            "SELECT p.pack FROM class_packs p JOIN students s ON s.class_id = p.class_id \
             WHERE s.id = $1 AND p.pack_id = $2",
        )
        .bind(student_id)
        .bind(pack_id)
        .fetch_optional(self.pool())
        .await?;
        row.map(|row| row.try_get("pack")).transpose()
    }
}
