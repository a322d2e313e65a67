//! The lesson asks before it tells (issue 27): every step opens with a
//! question, its text waits for the answer, and no sentence of the lesson
//! tells an exercise's answer before the lesson has asked it.

use fingercal::app::{AppState, ExerciseSet, Lesson, Teaching};

fn solution(t: &mut Teaching, _: &mut AppState) -> String {
    t.solve_lesson_json().unwrap()
}

/// Walks the whole lesson in order, as a student who answers each question
/// with `answer` (`None`: skips it).
fn walk(answer: impl Fn(&mut Teaching, &mut AppState) -> Option<String>) -> (Teaching, AppState) {
    let (mut t, mut s) = (Teaching::default(), AppState::new());
    let steps = Lesson::builtin().steps.len();
    for k in 0..steps {
        t.open_lesson_step(&mut s, k);
        let step = &Lesson::builtin().steps[k];
        for (i, id) in step.ask.iter().enumerate() {
            let json: serde_json::Value = serde_json::from_str(&t.lesson_json(&s)).unwrap();
            let q = &json["questions"];
            assert_eq!(q["asking"], id.as_str(), "step {}: {q}", k + 1);
            assert_eq!(q["explanation_shown"], false, "step {} shows its text before question {i}", k + 1);
            assert!(!t.explanation_shown());
            match answer(&mut t, &mut s) {
                Some(a) => {
                    t.answer_lesson_json(&a).unwrap_or_else(|e| panic!("step {}, {id}: {e}", k + 1));
                }
                None => t.skip_lesson_question().unwrap(),
            }
        }
        assert!(t.explanation_shown(), "step {} after its questions", k + 1);
        assert!(s.error.is_none(), "step {}: {:?}", k + 1, s.error);
    }
    (t, s)
}

#[test]
fn every_step_asks_an_exercise_and_the_self_check_closes_the_lesson() {
    let set = ExerciseSet::builtin();
    let lesson = Lesson::builtin();
    let mut asked = Vec::new();
    for step in &lesson.steps {
        assert!(!step.ask.is_empty(), "{} asks nothing", step.title);
        for id in &step.ask {
            let ex = set.exercises.iter().find(|e| e.id == *id);
            let ex = ex.unwrap_or_else(|| panic!("{}: no exercise `{id}`", step.title));
            // A prediction, judged on its own session with the step's model
            // (the answer widget lists the step's parameters).
            let kind = ex.kind;
            use fingercal::app::AnswerKind as K;
            let same_model = ex.state.contains("sensors=") == step.state.contains("sensors=");
            assert!(!matches!(kind, K::Control | K::Poses) && same_model, "{id}");
            assert!(!asked.contains(id), "`{id}` is asked twice");
            asked.push(id.clone());
        }
    }
    assert_eq!(lesson.steps.last().unwrap().ask.len(), 5, "the self-check asks five");
}

#[test]
fn the_lesson_walked_with_right_answers_scores_and_records_every_question() {
    let (t, _) = walk(|t, s| Some(solution(t, s)));
    let asked: Vec<String> = Lesson::builtin().steps.iter().flat_map(|s| s.ask.clone()).collect();
    for id in &asked {
        let r = &t.exercises.records[id];
        assert!(r.correct && r.tries == 1 && !r.first_answer.is_empty(), "{id}: {r:?}");
    }
    let replies = t.step_replies();
    assert_eq!(replies.len(), 5, "the self-check's replies");
    assert!(replies.iter().all(|(_, r)| r.correct == Some(true)), "{:?}", replies);
    assert_eq!(t.step_score(), (5, 0, 5));
}

#[test]
fn a_skipped_question_is_recorded_and_a_wrong_one_shows_the_engines_answer() {
    let (t, _) = walk(|_, _| None);
    assert!(t.exercises.records.values().all(|r| r.skipped && r.tries == 0));
    assert_eq!(t.step_score(), (0, 5, 5), "the self-check, all skipped");
    // SVD and rank answered wrong: the text shows, with the engine's answer.
    let svd = Lesson::builtin().steps.iter().position(|s| s.title == "SVD and rank").unwrap();
    let (mut t, mut s) = (Teaching::default(), AppState::new());
    t.open_lesson_step(&mut s, svd);
    let right: f64 = solution(&mut t, &mut s).parse().unwrap();
    let out: serde_json::Value =
        serde_json::from_str(&t.answer_lesson_json(&format!("{}", right + 5.0)).unwrap()).unwrap();
    assert_eq!(out["correct"], false);
    let (_, reply) = t.step_replies()[0];
    assert_eq!((reply.correct, reply.truth.as_str()), (Some(false), format!("{right}").as_str()));
    assert!(t.explanation_shown());
    assert!(t.answer_lesson_json("3").unwrap_err().contains("asks nothing"));
    // Reopened, the step is answered: its text shows at once, in the same state.
    let now = s.url_state().to_hash();
    t.open_lesson_step(&mut s, svd);
    assert!(t.explanation_shown());
    assert_eq!(s.url_state().to_hash(), now);
}

/// The words of a sentence, α spelled alpha, without punctuation.
fn words(sentence: &str) -> Vec<String> {
    sentence
        .replace('α', "alpha")
        .split(|c: char| !(c.is_alphanumeric() || c == '.' || c == '_'))
        .map(|w| w.trim_end_matches('.').to_lowercase())
        .filter(|w| !w.is_empty())
        .collect()
}

/// Whether `sentence` tells the exercise's answer (`json`, in the JS API's
/// form): every parameter it names (one name beside a word of the
/// exercise's title); its number (at the precisions a
/// student would read it) beside a word of the exercise's title; or its
/// option's label. Poses and controls are not answers that prose can give.
fn tells(sentence: &str, ex: &fingercal::app::Exercise, json: &serde_json::Value) -> bool {
    use fingercal::app::AnswerKind as K;
    let w = words(sentence);
    let topic = words(&ex.title).into_iter().filter(|t| t.len() >= 5).any(|t| w.contains(&t));
    match ex.kind {
        // One name alone is told only beside the question's topic.
        K::Parameters => {
            let names: Vec<String> = json
                .as_array()
                .map_or(Vec::new(), |a| a.iter().filter_map(|n| n.as_str()).map(str::to_lowercase).collect());
            !names.is_empty() && names.iter().all(|n| w.contains(n)) && (names.len() > 1 || topic)
        }
        // A number that names a table, a section or a figure is no answer.
        K::Number => {
            let Some(x) = json.as_f64() else { return false };
            let forms = [format!("{x}"), format!("{x:.0}"), format!("{x:.1}"), format!("{x:.2}")];
            let cited = |i: usize| i > 0 && ["table", "section", "fig", "figure", "step"].contains(&w[i - 1].as_str());
            topic && (0..w.len()).any(|i| forms.contains(&w[i]) && !cited(i))
        }
        K::Option => json
            .as_u64()
            .and_then(|k| ex.options.get(k as usize))
            .is_some_and(|(_, label)| sentence.to_lowercase().contains(&label.to_lowercase())),
        K::Poses | K::Control => false,
    }
}

#[test]
fn no_lesson_sentence_tells_an_answer_before_the_lesson_asks_for_it() {
    let lesson = Lesson::builtin();
    let asked_at = |id: &str| lesson.steps.iter().position(|s| s.ask.iter().any(|a| a == id));
    let mut t = Teaching::default();
    let mut s = AppState::new();
    let mut told = Vec::new();
    for ex in &ExerciseSet::builtin().exercises {
        let json = t.solve_exercise(&mut s, &ex.id).unwrap();
        let json: serde_json::Value = serde_json::from_str(&json).unwrap();
        // Steps before the one that asks it; all of them when none does.
        let before = asked_at(&ex.id).unwrap_or(lesson.steps.len());
        for (k, step) in lesson.steps.iter().enumerate().take(before) {
            for p in &step.paragraphs {
                for sentence in p.split(". ") {
                    if tells(sentence, ex, &json) {
                        told.push(format!("{} (answer {json}) told in step {}: \"{sentence}\"", ex.id, k + 1));
                    }
                }
            }
        }
    }
    assert!(told.is_empty(), "the lesson tells answers before it asks:\n{}", told.join("\n"));
}

#[test]
fn a_sentence_that_tells_an_answer_is_caught() {
    let set = ExerciseSet::builtin();
    let ex = |id: &str| set.exercises.iter().find(|e| e.id == id).unwrap();
    let sv = ex("planar-zero-sv");
    assert!(tells("For planar motion, 3 of the 12 singular values of Table 2 are zero", sv, &serde_json::json!(3.0)));
    assert!(!tells("Table 3 lists them", sv, &serde_json::json!(3.0)));
    let never = ex("never-moves");
    assert!(tells("α4 and beta4 turn frame 4 about the LED", never, &serde_json::json!(["alpha4", "beta4"])));
    assert!(!tells("α4 turns frame 4", never, &serde_json::json!(["alpha4", "beta4"])));
}
