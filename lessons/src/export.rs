//! Names in spreadsheets. Grades and standings go out as CSV for teachers to open in a spreadsheet, and the names in
//! them (nicknames, team names, file names) are typed by students. A cell starting with `=`, `+`, `-` or `@` is
//! run as a formula by spreadsheets, so such a name is written with a leading apostrophe: shown as plain text.

use std::borrow::Cow;

/// `text` as a spreadsheet shows it literally (CSV quoting is the writer's job).
pub fn spreadsheet_safe(text: &str) -> Cow<'_, str> {
    if text.starts_with(['=', '+', '-', '@']) { Cow::Owned(format!("'{text}")) } else { Cow::Borrowed(text) }
}

#[cfg(test)]
mod tests {
    use super::spreadsheet_safe;

    #[test]
    fn a_name_a_spreadsheet_would_run_is_defused_and_others_are_left_alone() {
        assert_eq!(spreadsheet_safe("=HYPERLINK(\"x\")"), "'=HYPERLINK(\"x\")");
        assert_eq!(spreadsheet_safe("@SUM(A1)"), "'@SUM(A1)");
        assert_eq!(spreadsheet_safe("-2+3"), "'-2+3");
        assert_eq!(spreadsheet_safe("+81"), "'+81");
        assert_eq!(spreadsheet_safe("aiko"), "aiko");
        assert_eq!(spreadsheet_safe("Team = Rockets"), "Team = Rockets");
        assert_eq!(spreadsheet_safe(""), "");
    }
}
