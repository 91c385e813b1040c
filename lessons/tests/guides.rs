//! Teacher's guides and course plans: the built-in ones are whole and consistent, and every broken plan or guide
//! a teacher could write is named by its field.

#![allow(clippy::unwrap_used)]

use lessons::plan::{CoursePlan, builtin_plans, plan_problems};

fn plan(id: &str) -> CoursePlan {
    builtin_plans().iter().find(|p| p.id == id).unwrap().clone()
}

fn problems(plan: &CoursePlan) -> Vec<String> {
    plan_problems(plan, lessons::builtin_packs()).iter().map(ToString::to_string).collect()
}

#[test]
fn the_built_in_plans_are_ten_weeks_of_existing_lessons_each_taught_once() {
    assert_eq!(builtin_plans().len(), lessons::plan::PLANS.len(), "a built-in plan does not parse");
    for plan in builtin_plans() {
        assert_eq!(problems(plan), Vec::<String>::new(), "{}", plan.id);
        assert_eq!(plan.weeks.len(), 10, "{} is a ten-week plan", plan.id);
        // The final tournament's lesson is one the course teaches, of the plan's league.
        let (_, lesson) = lessons::find(lessons::builtin_packs(), &plan.final_tournament.lesson).unwrap();
        assert_eq!(lesson.challenge, plan.challenge, "{}", plan.id);
    }
    let leagues: Vec<_> = builtin_plans().iter().map(|p| p.challenge).collect();
    for league in
        [lessons::pack::Challenge::RescueLine, lessons::pack::Challenge::Soccer, lessons::pack::Challenge::Dance]
    {
        assert!(leagues.contains(&league), "no plan for {league:?}");
    }
}

#[test]
fn a_plan_naming_a_lesson_that_does_not_exist_is_told_which_week_and_what_there_is() {
    let mut broken = plan("soccer-ten-weeks");
    broken.weeks[2].lessons[1] = "soccer#bicycle-kick".to_owned();
    let found = problems(&broken);
    assert!(
        found.iter().any(|p| p.contains("weeks[2].lessons[1]") && p.contains("no lesson 'bicycle-kick'")),
        "{found:?}"
    );
    broken.weeks[0].lessons[0] = "first-steps drive-forward".to_owned();
    assert!(problems(&broken).iter().any(|p| p.contains("weeks[0].lessons[0]") && p.contains("PACK#LESSON")));
}

#[test]
fn a_lesson_taught_twice_or_a_week_longer_than_the_meeting_is_a_problem() {
    let mut twice = plan("rescue-line-ten-weeks");
    let again = twice.weeks[0].lessons[0].clone();
    twice.weeks[5].lessons.push(again);
    assert!(problems(&twice).iter().any(|p| p.contains("weeks[5]") && p.contains("already taught")));
    let mut long = plan("rescue-line-ten-weeks");
    let all: Vec<String> = long.weeks.iter_mut().skip(3).flat_map(|w| std::mem::take(&mut w.lessons)).collect();
    long.weeks[3].lessons = all;
    let found = problems(&long);
    assert!(found.iter().any(|p| p.contains("weeks[3].lessons") && p.contains("90 min meeting")), "{found:?}");
}

#[test]
fn the_final_tournament_must_fit_its_league_and_be_taught() {
    let mut soccer = plan("soccer-ten-weeks");
    soccer.final_tournament.format = None;
    assert!(problems(&soccer).iter().any(|p| p.contains("final_tournament.format") && p.contains("needs a format")));
    soccer.final_tournament.format = Some("league-of-legends".to_owned());
    assert!(problems(&soccer).iter().any(|p| p.contains("'league-of-legends' is not")));
    let mut rescue = plan("rescue-line-ten-weeks");
    rescue.final_tournament.format = Some("knockout".to_owned());
    assert!(problems(&rescue).iter().any(|p| p.contains("only Soccer tournaments have a format")));
    let mut untaught = plan("rescue-line-ten-weeks");
    untaught.final_tournament.lesson = "rescue-line#evacuation".to_owned();
    for week in &mut untaught.weeks {
        week.lessons.retain(|l| l != "rescue-line#evacuation");
    }
    assert!(problems(&untaught).iter().any(|p| p.contains("never teaches")));
    let mut silly = plan("rescue-line-ten-weeks");
    silly.final_tournament.seeds = 0;
    silly.final_tournament.minutes = 600;
    let found = problems(&silly);
    assert!(
        found.iter().any(|p| p.contains("final_tournament.seeds"))
            && found.iter().any(|p| p.contains("final_tournament.minutes"))
    );
}

#[test]
fn a_plan_missing_a_translation_names_the_text() {
    let mut plan = plan("dance-ten-weeks");
    plan.weeks[4].notes.remove("ja");
    plan.title.insert("ja".to_owned(), "   ".to_owned());
    let found = problems(&plan);
    assert!(found.iter().any(|p| p.contains("weeks[4].notes") && p.contains("'ja'")), "{found:?}");
    assert!(found.iter().any(|p| p.contains("title: has no 'ja' text")), "{found:?}");
}

#[test]
fn a_plan_file_with_a_misspelt_field_is_refused_with_the_field() {
    let text = lessons::plan::PLANS[0].1.replace("\"minutes_per_week\"", "\"minutes_per_weak\"");
    let err = sim_core::data::parse_strict::<CoursePlan>("my-plan.json", &text).unwrap_err().to_string();
    assert!(err.contains("my-plan.json") && err.contains("minutes_per_weak"), "{err}");
}

#[test]
fn guides_are_checked_like_the_rest_of_the_pack() {
    let mut pack = lessons::builtin_packs().iter().find(|p| p.id == "rescue-line").unwrap().clone();
    let at = pack.lessons.iter().position(|l| l.id == "sharp-corners").unwrap();
    let guide = pack.lessons[at].guide.as_mut().unwrap();
    guide.rubric.remove("ja");
    guide.prerequisites.push("evacuation".to_owned()); // a later lesson
    guide.prerequisites.push("soccer#no-such-lesson".to_owned());
    let found: Vec<String> = lessons::verify::static_problems(&pack).iter().map(ToString::to_string).collect();
    assert!(found.iter().any(|p| p.contains("sharp-corners: guide.rubric: has no 'ja' text")), "{found:?}");
    assert!(found.iter().any(|p| p.contains("guide.prerequisites[1]") && p.contains("'evacuation'")), "{found:?}");
    assert!(found.iter().any(|p| p.contains("guide.prerequisites[2]")), "{found:?}");
}

#[test]
fn every_built_in_lesson_has_a_guide_and_the_printed_guide_has_every_section() {
    let packs = lessons::builtin_packs();
    for pack in packs {
        for lesson in &pack.lessons {
            assert!(lesson.guide.is_some(), "{}#{} has no teacher's guide", pack.id, lesson.id);
        }
    }
    let (pack, lesson) = lessons::find(packs, "rescue-line#lost-line").unwrap();
    let en = lessons::guide::guide_markdown(pack, lesson, "en");
    for heading in [
        "Objectives",
        "Before this lesson",
        "Common misconceptions",
        "Report question",
        "Answer key",
        "Rubric",
        "Timing",
    ] {
        assert!(en.contains(&format!("### {heading}")), "{heading} missing:\n{en}");
    }
    assert!(en.contains("rescue-line#lost-line, 40 min"));
    let ja = lessons::guide::guide_markdown(pack, lesson, "ja");
    assert!(ja.contains("### ねらい") && ja.contains("40 分"), "{ja}");
    let plan = lessons::plan::plan_markdown(&plan("rescue-line-ten-weeks"), packs, "ja");
    assert!(plan.contains("## 第 1 週") && plan.contains("最後のクラス大会"), "{plan}");
    // A lesson without a guide says so instead of printing empty sections.
    let mut bare = lesson.clone();
    bare.guide = None;
    assert!(lessons::guide::guide_markdown(pack, &bare, "en").contains("no teacher's guide yet"));
}

#[test]
fn a_misspelt_field_inside_a_written_out_scenario_is_named() {
    let pack = lessons::PACKS[0].2.replacen("\"border_walls\"", "\"border_wall\"", 1);
    let err = lessons::parse_pack("my-pack.json", &pack).unwrap_err().to_string();
    assert!(err.contains("border_wall") && err.contains("in the scenario") && !err.contains("untagged enum"), "{err}");
}
