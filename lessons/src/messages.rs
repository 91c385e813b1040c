//! The grader's words in every language: the `grade.*` entries of the interface's translation files
//! (`assets/i18n/LANG.json`), so a new language is one more file for the page and the grader alike. A printed
//! teacher's guide and course plan use the same files' `guide.*` and `teacher.plan_*` entries.

use std::collections::BTreeMap;
use std::sync::OnceLock;

/// `(language, translation file)` of every language the grader speaks; English first.
pub const LANGUAGES: &[(&str, &str)] =
    &[("en", include_str!("../../assets/i18n/en.json")), ("ja", include_str!("../../assets/i18n/ja.json"))];

type Table = BTreeMap<String, String>;

fn tables() -> &'static BTreeMap<&'static str, Table> {
    static TABLES: OnceLock<BTreeMap<&'static str, Table>> = OnceLock::new();
    TABLES.get_or_init(|| {
        LANGUAGES
            .iter()
            .map(|(language, text)| (*language, serde_json::from_str::<Table>(text).unwrap_or_default()))
            .collect()
    })
}

/// Whether the grader speaks `language`.
pub fn speaks(language: &str) -> bool {
    LANGUAGES.iter().any(|(l, _)| *l == language)
}

/// The text of `key` in `language` (English when missing there) with each `{name}` replaced by its value.
pub fn say(language: &str, key: &str, params: &[(&str, String)]) -> String {
    let tables = tables();
    let template = tables
        .get(language)
        .and_then(|t| t.get(key))
        .or_else(|| tables.get("en").and_then(|t| t.get(key)))
        .cloned()
        .unwrap_or_else(|| key.to_owned());
    params.iter().fold(template, |text, (name, value)| text.replace(&format!("{{{name}}}"), value))
}

/// Every `grade.*` key of the English file (to check that every language has them all).
pub fn keys() -> Vec<&'static str> {
    tables()
        .get("en")
        .map(|t| t.keys().filter(|k| k.starts_with("grade.")).map(String::as_str).collect())
        .unwrap_or_default()
}

/// The `grade.*` keys missing from `language`.
pub fn missing(language: &str) -> Vec<&'static str> {
    let table = tables().get(language);
    keys().into_iter().filter(|k| table.is_none_or(|t| !t.contains_key(*k))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_language_has_every_grader_message() {
        assert!(keys().len() > 20, "{:?}", keys());
        for (language, _) in LANGUAGES {
            assert_eq!(missing(language), Vec::<&str>::new(), "{language}");
        }
        assert_eq!(say("ja", "no.such.key", &[]), "no.such.key");
    }
}
