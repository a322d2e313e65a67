//! The guided lesson: about ten steps through the paper, read from
//! `assets/lesson.md` so that a teacher can edit or translate them without
//! touching code. Each step names the views it is about and one action.

use std::sync::OnceLock;

use super::blocks::{comma_list, read_blocks, Block, Format, KeyLine};
use crate::app::session::UrlState;

/// The lesson shipped with the app.
pub const LESSON_MD: &str = include_str!("../../../assets/lesson.md");

/// What a step's *Try it* button does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LessonAction {
    ShowFrames,
    Play,
    ExploreIdentified1,
    ExploreNull,
    Reduce,
    ScalingNone,
    ScalingExtremal,
    GnStep,
    Run,
    SelectPoses,
    MonteCarlo,
    /// Least squares and errors in variables side by side.
    CompareEstimators,
    /// Fixes the sensor parameters the trial cannot identify.
    FixSensors,
    /// A slider, not a button: the simulated curl's share of full flexion.
    JointRange,
    /// A slider: Hayati's beta2, the PIP axis tilted toward the MCP axis.
    Tilt,
}

impl LessonAction {
    const ALL: [(&'static str, LessonAction); 15] = [
        ("show_frames", LessonAction::ShowFrames),
        ("play", LessonAction::Play),
        ("explore_identified_1", LessonAction::ExploreIdentified1),
        ("explore_null", LessonAction::ExploreNull),
        ("reduce", LessonAction::Reduce),
        ("scaling_none", LessonAction::ScalingNone),
        ("scaling_extremal", LessonAction::ScalingExtremal),
        ("gn_step", LessonAction::GnStep),
        ("run", LessonAction::Run),
        ("select_poses", LessonAction::SelectPoses),
        ("montecarlo", LessonAction::MonteCarlo),
        ("compare_estimators", LessonAction::CompareEstimators),
        ("fix_sensors", LessonAction::FixSensors),
        ("joint_range", LessonAction::JointRange),
        ("tilt", LessonAction::Tilt),
    ];

    pub fn parse(s: &str) -> Option<LessonAction> {
        Self::ALL.iter().find(|(n, _)| *n == s).map(|(_, a)| *a)
    }

    pub fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|(n, _)| *n).collect()
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct LessonStep {
    pub title: String,
    /// Layout names of the views to bring into sight and outline.
    pub views: Vec<String>,
    pub action: Option<(LessonAction, String)>,
    /// The state the step opens in, in the link format (`trial=trial1&iter=0`).
    pub state: String,
    /// Paragraphs; `**bold**` marks strong text.
    pub paragraphs: Vec<String>,
    /// The exercises the step asks before its text shows (`ask:` ids).
    pub ask: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Lesson {
    pub steps: Vec<LessonStep>,
}

impl Lesson {
    /// Parses the lesson format (see the comment at the top of `assets/lesson.md`).
    /// Errors name the line.
    pub fn parse(text: &str) -> Result<Lesson, String> {
        let format = Format { keys: &["views", "state", "try", "ask"], tail: None };
        let steps = read_blocks(text, &format).into_iter().map(step_of).collect::<Result<Vec<_>, _>>()?;
        if steps.is_empty() {
            return Err("lesson.md: no steps (each step starts with a `## ` heading)".into());
        }
        Ok(Lesson { steps })
    }

    /// The shipped lesson (parsed once; its tests keep it valid).
    pub fn builtin() -> &'static Lesson {
        static LESSON: OnceLock<Lesson> = OnceLock::new();
        LESSON.get_or_init(|| Lesson::parse(LESSON_MD).unwrap_or_default())
    }
}

fn step_of(block: Block) -> Result<LessonStep, String> {
    let mut step = LessonStep {
        title: block.title,
        views: Vec::new(),
        action: None,
        state: String::new(),
        paragraphs: block.paragraphs,
        ask: Vec::new(),
    };
    for KeyLine { line, key, value: v } in &block.keys {
        let at = |msg: String| format!("lesson.md, line {line}: {msg}");
        match key.as_str() {
            "views" => step.views = comma_list(v).into_iter().map(str::to_string).collect(),
            "ask" => step.ask = comma_list(v).into_iter().map(str::to_string).collect(),
            "state" => {
                if UrlState::pairs(v).any(|(k, _)| k == "lesson") {
                    return Err(at("state: a step's state cannot open another step (`lesson=`)".into()));
                }
                // A step's state is an exercise's setup (`setup.rs`): the link's keys and the scene's.
                super::setup::Setup::parse(v).map_err(|b| at(format!("state: {b}")))?;
                step.state = v.trim().to_string();
            }
            _ => {
                let (name, label) = v.split_once('|').unwrap_or((v, v));
                let action = LessonAction::parse(name.trim()).ok_or_else(|| {
                    at(format!("unknown action `{}`: use one of {}", name.trim(), LessonAction::names().join(", ")))
                })?;
                step.action = Some((action, label.trim().to_string()));
            }
        }
    }
    Ok(step)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_lesson_has_seventeen_steps_and_a_self_check_each_with_text_views_and_a_question() {
        let lesson = Lesson::parse(LESSON_MD).unwrap();
        assert_eq!(lesson.steps.len(), 18);
        let (last, steps) = lesson.steps.split_last().unwrap();
        assert_eq!((last.title.as_str(), last.ask.len()), ("Self-check", 5));
        for s in steps {
            assert!(!s.views.is_empty() && s.action.is_some() && (1..=2).contains(&s.ask.len()), "{}", s.title);
        }
        for s in &lesson.steps {
            let sentences: usize = s.paragraphs.iter().map(|p| p.matches(". ").count() + 1).sum();
            assert!((2..=9).contains(&sentences), "{}: {sentences} sentences", s.title);
            // Each step cites the paper: a section, figure or table.
            let text = s.paragraphs.join(" ");
            let cites = text.to_lowercase().contains("section") || text.contains("Fig.") || text.contains("Table");
            assert!(cites, "{}", s.title);
        }
        assert_eq!(lesson.steps[4].action.as_ref().map(|a| a.0), Some(LessonAction::ExploreNull));
        // Every step declares where it starts: a sample a link can load, or a simulation.
        let stems: Vec<&str> = crate::samples::SAMPLES.iter().map(|x| x.file.trim_end_matches(".csv")).collect();
        for s in &lesson.steps {
            let trial = s.state.split('&').find_map(|kv| kv.strip_prefix("trial="));
            let simulated = s.state.split('&').any(|kv| kv.starts_with("sim="));
            assert!(simulated || trial.is_some_and(|t| stems.contains(&t)), "{}: state `{}`", s.title, s.state);
        }
    }

    #[test]
    fn bad_lessons_name_the_line() {
        let e = Lesson::parse("# t\n\n## One\ntry: dance | Dance\ntext\n").unwrap_err();
        assert!(e.starts_with("lesson.md, line 4: unknown action `dance`"), "{e}");
        assert!(Lesson::parse("no steps at all").is_err());
        let l = Lesson::parse("## A\nviews: a, b\nOne.\n\n**Two** three.\n## B\nx").unwrap();
        assert_eq!(l.steps[0].views, ["a", "b"]);
        assert_eq!(l.steps[0].paragraphs, ["One.", "**Two** three."]);
        assert_eq!(l.steps[1].paragraphs, ["x"]);
        let e = Lesson::parse("## A\nstate: method=newton\ntext\n").unwrap_err();
        assert!(e.starts_with("lesson.md, line 2: state: `method=newton`"), "{e}");
        assert!(Lesson::parse("## A\nstate: lesson=2\ntext\n").unwrap_err().contains("another step"));
    }
}

impl LessonAction {
    /// A slider step's range (`None`: a button).
    pub fn slider(self) -> Option<std::ops::RangeInclusive<f64>> {
        match self {
            LessonAction::JointRange => Some(0.3..=1.0),
            LessonAction::Tilt => Some(-0.05..=0.05),
            _ => None,
        }
    }
}
