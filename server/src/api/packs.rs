//! Lesson packs published to a class: the teacher publishes a pack of their own (checked as `arena lessons check`
//! checks it; every problem named with its lesson and field) or takes it off again; the class's students and
//! teacher list them, and the page shows them beside the built-in packs.

use axum::Json;
use axum::extract::{Path, State};
use serde_json::{Value, json};

use super::body::Body;
use super::classes::{find_class, own_class};
use super::{ApiError, AppState};
use crate::auth::Caller;

/// `GET /api/classes/{code}/packs` (the class's teacher and students): `{ "packs": [pack, …] }`.
pub async fn list(
    State(state): State<AppState>,
    caller: Caller,
    Path(code): Path<String>,
) -> Result<Json<Value>, ApiError> {
    let class = match &caller {
        Caller::Teacher(_) => own_class(&state, &caller, &code).await?,
        Caller::Student(student) => {
            let class = find_class(&state, &code).await?;
            if student.class_id != class.id {
                return Err(ApiError::forbidden("you are not in this class"));
            }
            class
        }
    };
    let packs: Vec<Value> =
        state.store.class_packs(class.id).await?.iter().filter_map(|text| serde_json::from_str(text).ok()).collect();
    Ok(Json(json!({ "packs": packs })))
}

/// `PUT /api/classes/{code}/packs` (its teacher), the body a lesson pack: published to the class (replacing a pack
/// with the same id); 422 listing every problem when it does not check out.
pub async fn publish(
    State(state): State<AppState>,
    caller: Caller,
    Path(code): Path<String>,
    Body(pack): Body<Value>,
) -> Result<Json<Value>, ApiError> {
    let class = own_class(&state, &caller, &code).await?;
    let text = pack.to_string();
    let checked = crate::packs::check(&text).map_err(|problems| {
        ApiError::invalid("pack", format!("the pack has {} problem(s) — {}", problems.len(), problems.join("; ")))
    })?;
    let replaced = state.store.publish_pack(class.id, &checked.id, &text).await?;
    Ok(Json(json!({ "id": checked.id, "lessons": checked.lessons.len(), "replaced": replaced })))
}

/// `DELETE /api/classes/{code}/packs/{pack}` (its teacher): the pack is no longer the class's. Grades already given
/// stay; hand-ins of its lessons are refused from now on.
pub async fn unpublish(
    State(state): State<AppState>,
    caller: Caller,
    Path((code, pack)): Path<(String, String)>,
) -> Result<Json<Value>, ApiError> {
    let class = own_class(&state, &caller, &code).await?;
    if !state.store.unpublish_pack(class.id, &pack).await? {
        return Err(ApiError::not_found(format!("the pack {pack} is not published to this class")));
    }
    Ok(Json(json!({ "id": pack, "unpublished": true })))
}
