//! The exercises: predict, then reveal. Read from `assets/exercises.md` (its
//! header comment is the format) so that a teacher writes or translates them
//! without touching code. The right answer is never in the file: each
//! exercise names a check, computed from the live engine (`checks.rs`).

use std::sync::OnceLock;

use super::blocks::{comma_list, read_blocks, Block, Format, KeyLine};
use super::setup::Setup;

/// The exercises shipped with the app.
pub const EXERCISES_MD: &str = include_str!("../../../assets/exercises.md");

/// What the student gives as an answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnswerKind {
    /// Ticked parameter names; right when the set equals the check's.
    Parameters,
    /// One of the `option:` lines; right when its key is the check's.
    Option,
    /// A number, right within the tolerance.
    Number,
    /// Clicked poses, judged by the check.
    Poses,
    /// Controls set in the app, judged live by the check.
    Control,
}

impl AnswerKind {
    pub const ALL: [AnswerKind; 5] =
        [AnswerKind::Parameters, AnswerKind::Option, AnswerKind::Number, AnswerKind::Poses, AnswerKind::Control];

    pub fn name(self) -> &'static str {
        match self {
            AnswerKind::Parameters => "parameters",
            AnswerKind::Option => "option",
            AnswerKind::Number => "number",
            AnswerKind::Poses => "poses",
            AnswerKind::Control => "control",
        }
    }
}

crate::names::named!(AnswerKind, "answer kind");

/// How near a number must be to the check's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    Absolute(f64),
    /// A fraction of the check's number (`25%` is 0.25).
    Relative(f64),
    /// Within a factor (`x2`: from half to twice).
    Factor(f64),
}

impl Tolerance {
    fn parse(s: &str) -> Option<Tolerance> {
        let s = s.trim();
        let t = if let Some(p) = s.strip_suffix('%') {
            Tolerance::Relative(p.trim().parse::<f64>().ok()? / 100.0)
        } else if let Some(f) = s.strip_prefix('x') {
            Tolerance::Factor(f.trim().parse().ok().filter(|f: &f64| *f >= 1.0)?)
        } else {
            Tolerance::Absolute(s.parse().ok()?)
        };
        let v = match t {
            Tolerance::Absolute(v) | Tolerance::Relative(v) | Tolerance::Factor(v) => v,
        };
        (v.is_finite() && v >= 0.0).then_some(t)
    }

    pub fn accepts(self, student: f64, truth: f64) -> bool {
        if !student.is_finite() {
            return false;
        }
        match self {
            Tolerance::Absolute(a) => (student - truth).abs() <= a + 1e-12 * truth.abs(),
            Tolerance::Relative(r) => (student - truth).abs() <= r * truth.abs(),
            Tolerance::Factor(f) => student > 0.0 && truth > 0.0 && student <= truth * f && student >= truth / f,
        }
    }

    /// In words, for the reveal ("within 25 %").
    pub fn describe(self) -> String {
        match self {
            Tolerance::Absolute(a) if a == 0.0 => "exactly".into(),
            Tolerance::Absolute(a) => format!("within {a}"),
            Tolerance::Relative(r) => format!("within {} %", r * 100.0),
            Tolerance::Factor(f) => format!("within a factor {f}"),
        }
    }
}

/// Which spectrum `zero_singular_values` counts in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpectrumOf {
    /// The unscaled D of the model's planar parameters (Table 2, left).
    Planar,
    /// The scaled D of the identified set.
    Identified,
}

/// An engine computation that gives an exercise's right answer.
#[derive(Debug, Clone, PartialEq)]
pub enum Check {
    NeverMovesTip,
    ZeroColumns,
    ZeroSingularValues(SpectrumOf),
    FirstRemoved,
    SigmaMinGrowth,
    RmsVsPaperSet,
    IdentifiedFullRank,
    ScalingChangesFit,
    KappaBelow(f64),
    ArrowDirection(String),
    ConditioningTrend([usize; 3]),
    McSpreadRatio(String, usize, usize),
    O1BeatsRandom,
    /// The share of fits (%) that must converge.
    Section36Claims(f64),
    ConvergedRms,
    ConvergedIterations,
    /// The VAF (%) that Table 4's final RMS leaves on the spread its initial column implies.
    VafFromTable4,
    CompareSignificant(String),
    ResidualPattern,
    UnidentifiableSensors,
    /// A parameter's extremal scale factor t_j (section 3.3), in its unit.
    ExtremalFactor(String),
    /// The same glove error as white noise and as a smooth non-linearity: which fits worse.
    SystematicGlove,
    /// κ at a share of the curl's full flexion against the full curl.
    KappaWithJointRange(f64),
    /// Where DH's common normal of z1 and z2 meets z1 at beta2 = ±B.
    DhOffsetJump(f64),
}

/// The directions `arrow_direction` compares a Jacobian column with.
pub const ARROW_DIRECTIONS: [&str; 7] = ["z-1", "z0", "z1", "link2", "tip_from_tracker", "around_z-1", "around_z1"];

/// κ's change between two pose counts, as `conditioning_trend` names it.
const TRENDS: [&str; 3] = ["falls", "flat", "rises"];

impl Check {
    /// Parses `name` or `name(arg, ...)`.
    pub fn parse(text: &str) -> Result<Check, String> {
        let text = text.trim();
        let (name, args) = match text.split_once('(') {
            Some((n, rest)) => {
                let inner = rest.strip_suffix(')').ok_or_else(|| format!("`{text}`: a `)` is missing"))?;
                (n.trim(), comma_list(inner))
            }
            None => (text, Vec::new()),
        };
        let want = |n: usize| {
            if args.len() == n {
                Ok(())
            } else {
                Err(format!("`{name}` takes {n} argument(s), not {}", args.len()))
            }
        };
        let count = |a: &str| a.parse::<usize>().ok().filter(|&n| n >= 1).ok_or(format!("`{a}` is not a pose count"));
        let check = match name {
            "never_moves_tip" => Check::NeverMovesTip,
            "zero_columns" => Check::ZeroColumns,
            "zero_singular_values" => {
                want(1)?;
                match args[0] {
                    "planar" => Check::ZeroSingularValues(SpectrumOf::Planar),
                    "identified" => Check::ZeroSingularValues(SpectrumOf::Identified),
                    a => return Err(format!("`{a}`: use planar or identified")),
                }
            }
            "first_removed" => Check::FirstRemoved,
            "sigma_min_growth" => Check::SigmaMinGrowth,
            "rms_vs_paper_set" => Check::RmsVsPaperSet,
            "identified_full_rank" => Check::IdentifiedFullRank,
            "scaling_changes_fit" => Check::ScalingChangesFit,
            "kappa_below" => {
                want(1)?;
                let k = args[0].parse::<f64>().ok().filter(|k| *k > 1.0 && k.is_finite());
                Check::KappaBelow(k.ok_or(format!("`{}` is not a condition number above 1", args[0]))?)
            }
            "arrow_direction" => {
                want(1)?;
                Check::ArrowDirection(args[0].to_string())
            }
            "conditioning_trend" => {
                want(3)?;
                Check::ConditioningTrend([count(args[0])?, count(args[1])?, count(args[2])?])
            }
            "mc_spread_ratio" => {
                want(3)?;
                Check::McSpreadRatio(args[0].to_string(), count(args[1])?, count(args[2])?)
            }
            "o1_beats_random" => Check::O1BeatsRandom,
            "section36_claims" => {
                want(1)?;
                let p = args[0].parse::<f64>().ok().filter(|p| *p > 0.0 && *p <= 100.0);
                Check::Section36Claims(p.ok_or(format!("`{}` is not a percentage from 0 to 100", args[0]))?)
            }
            "converged_rms" => Check::ConvergedRms,
            "converged_iterations" => Check::ConvergedIterations,
            "vaf_from_table_4" => Check::VafFromTable4,
            "compare_significant" => {
                want(1)?;
                Check::CompareSignificant(args[0].to_string())
            }
            "residual_pattern" => Check::ResidualPattern,
            "unidentifiable_sensors" => Check::UnidentifiableSensors,
            "extremal_factor" => {
                want(1)?;
                Check::ExtremalFactor(args[0].to_string())
            }
            "systematic_glove" => Check::SystematicGlove,
            "kappa_with_joint_range" => Check::KappaWithJointRange(share(args.first().copied())?),
            "dh_offset_jump" => Check::DhOffsetJump(share(args.first().copied())?),
            other => return Err(format!("unknown check `{other}`")),
        };
        let takes = arguments(&check);
        want(takes)?;
        Ok(check)
    }

    /// The answer kind the check serves.
    pub fn kind(&self) -> AnswerKind {
        use Check as C;
        match self {
            C::NeverMovesTip | C::ZeroColumns | C::FirstRemoved | C::UnidentifiableSensors => AnswerKind::Parameters,
            C::ZeroSingularValues(_)
            | C::McSpreadRatio(..)
            | C::ConvergedRms
            | C::ConvergedIterations
            | C::VafFromTable4
            | C::ExtremalFactor(_) => AnswerKind::Number,
            C::IdentifiedFullRank | C::KappaBelow(_) => AnswerKind::Control,
            C::O1BeatsRandom => AnswerKind::Poses,
            _ => AnswerKind::Option,
        }
    }

    /// Every key an option check can return (`None`: the exercise's own keys,
    /// each of which must be a direction).
    pub fn keys(&self) -> Option<Vec<String>> {
        let list = |k: &[&str]| Some(k.iter().map(|s| s.to_string()).collect());
        match self {
            Check::SigmaMinGrowth => list(&["none", "flat", "linear", "quadratic"]),
            Check::RmsVsPaperSet => list(&["same", "higher", "lower", "rank_deficient"]),
            Check::ScalingChangesFit => list(&["same", "different", "rank_deficient"]),
            Check::ConditioningTrend(_) => {
                let mut keys = vec!["rank_deficient".to_string()];
                keys.extend(TRENDS.iter().flat_map(|a| TRENDS.iter().map(move |b| format!("{a}_{b}"))));
                Some(keys)
            }
            Check::Section36Claims(_) => list(&[
                "all",
                "convergence+angles",
                "convergence+lengths",
                "angles+lengths",
                "convergence",
                "angles",
                "lengths",
                "none",
            ]),
            Check::CompareSignificant(_) => list(&["explained", "not_explained", "no_se"]),
            Check::ResidualPattern => list(&["white", "mixed", "repeats"]),
            Check::SystematicGlove => list(&["white", "systematic", "same"]),
            Check::KappaWithJointRange(_) => list(&["rises", "falls", "same"]),
            Check::DhOffsetJump(_) => list(&["opposite", "same_side", "near"]),
            _ => None,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Exercise {
    /// A short stable name: the key of the student's record.
    pub id: String,
    pub title: String,
    /// The starting state (`AppState::apply_setup`).
    pub state: String,
    pub views: Vec<String>,
    pub manipulate: String,
    pub kind: AnswerKind,
    /// (key, label) of each option.
    pub options: Vec<(String, String)>,
    pub tolerance: Option<Tolerance>,
    pub check: Check,
    pub hint: String,
    /// Applied on top of the state on Reveal.
    pub reveal_state: Option<String>,
    pub question: Vec<String>,
    pub reveal: Vec<String>,
}

impl Exercise {
    /// The label of the option with this key.
    pub fn option_label(&self, key: &str) -> Option<&str> {
        self.options.iter().find(|(k, _)| k == key).map(|(_, label)| label.as_str())
    }

    /// A prediction: its `manipulate:` line starts "nothing". Its views
    /// could show the answer, so they wait for the first answer.
    pub fn predicts_first(&self) -> bool {
        self.manipulate.starts_with("nothing")
    }
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExerciseSet {
    pub exercises: Vec<Exercise>,
}

const KEYS: [&str; 10] =
    ["id", "state", "views", "manipulate", "kind", "option", "tolerance", "check", "hint", "reveal_state"];

impl ExerciseSet {
    /// Parses the exercise format (the comment at the top of
    /// `assets/exercises.md`). Errors name the line.
    pub fn parse(text: &str) -> Result<ExerciseSet, String> {
        let format = Format { keys: &KEYS, tail: Some("reveal") };
        let exercises = read_blocks(text, &format).into_iter().map(exercise_of).collect::<Result<Vec<_>, _>>()?;
        if exercises.is_empty() {
            return Err("exercises.md: no exercises (each starts with a `## ` heading)".into());
        }
        for (k, e) in exercises.iter().enumerate() {
            if exercises[..k].iter().any(|o| o.id == e.id) {
                return Err(format!("exercises.md: exercise `{}`: its id `{}` is used twice", e.title, e.id));
            }
        }
        Ok(ExerciseSet { exercises })
    }

    /// The shipped exercises (parsed once; their tests keep them valid).
    pub fn builtin() -> &'static ExerciseSet {
        static SET: OnceLock<ExerciseSet> = OnceLock::new();
        SET.get_or_init(|| ExerciseSet::parse(EXERCISES_MD).unwrap_or_default())
    }

    pub fn position(&self, id: &str) -> Option<usize> {
        self.exercises.iter().position(|e| e.id == id)
    }
}

fn at(line: usize, msg: String) -> String {
    format!("exercises.md, line {line}: {msg}")
}

/// An exercise from its block; errors name the line.
fn exercise_of(b: Block) -> Result<Exercise, String> {
    let one = |key: &str| b.get(key).map(|(l, v)| (l, v.to_string()));
    let need = |key: &str| one(key).ok_or_else(|| at(b.line, format!("exercise `{}` has no `{key}:`", b.title)));
    let (_, id) = need("id")?;
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-') {
        return Err(at(b.line, format!("id `{id}`: use letters, digits and -")));
    }
    let (line, state) = need("state")?;
    Setup::parse(&state).map_err(|e| at(line, format!("state: {e}")))?;
    let reveal_state = match one("reveal_state") {
        Some((line, s)) => {
            Setup::parse(&s).map_err(|e| at(line, format!("reveal_state: {e}")))?;
            Some(s)
        }
        None => None,
    };
    let (line, kind) = need("kind")?;
    let kind = kind
        .parse::<AnswerKind>()
        .map_err(|_| at(line, format!("kind `{kind}`: use {}", crate::names::expected::<AnswerKind>())))?;
    let (line, check) = need("check")?;
    let check = Check::parse(&check).map_err(|e| at(line, format!("check: {e}")))?;
    if check.kind() != kind {
        return Err(at(line, format!("the check answers the kind `{}`, not `{}`", check.kind().name(), kind.name())));
    }
    let options = options_of(&b, &check, kind)?;
    let tolerance = match (kind, one("tolerance")) {
        (AnswerKind::Number, Some((line, t))) => {
            Some(Tolerance::parse(&t).ok_or_else(|| at(line, format!("tolerance `{t}`: use 0, A, P% or xF")))?)
        }
        (AnswerKind::Number, None) => return Err(at(b.line, "a number exercise needs `tolerance:`".into())),
        _ => None,
    };
    if b.paragraphs.is_empty() || b.tail.is_empty() {
        return Err(at(b.line, format!("exercise `{}` needs a question and a `reveal:`", b.title)));
    }
    let views = one("views").map_or(Vec::new(), |(_, v)| comma_list(&v).into_iter().map(str::to_string).collect());
    Ok(Exercise {
        id,
        title: b.title.clone(),
        state,
        views,
        manipulate: one("manipulate").map_or(String::new(), |(_, v)| v),
        kind,
        options,
        tolerance,
        check,
        hint: need("hint")?.1,
        reveal_state,
        question: b.paragraphs.clone(),
        reveal: b.tail.clone(),
    })
}

fn options_of(b: &Block, check: &Check, kind: AnswerKind) -> Result<Vec<(String, String)>, String> {
    let mut options = Vec::new();
    for KeyLine { line, key: k, value: v } in b.keys.iter().filter(|k| k.key == "option") {
        let (key, label) = v.split_once('=').ok_or_else(|| at(*line, format!("{k}: write KEY = label")))?;
        let key = key.trim().to_string();
        let known = check.keys().map_or(ARROW_DIRECTIONS.contains(&key.as_str()), |keys| keys.contains(&key));
        if !known {
            return Err(at(*line, format!("option `{key}`: the check never answers it")));
        }
        options.push((key, label.trim().to_string()));
    }
    if kind == AnswerKind::Option {
        if options.len() < 2 {
            return Err(at(b.line, format!("exercise `{}` needs two `option:` lines or more", b.title)));
        }
        if let Some(missing) = check.keys().and_then(|keys| {
            keys.into_iter().find(|k| !options.iter().any(|(o, _)| o == k) && option_is_reachable(check, k))
        }) {
            return Err(at(b.line, format!("exercise `{}`: no option for the answer `{missing}`", b.title)));
        }
    }
    Ok(options)
}

/// Of a check's keys, those a teacher must offer (the trend check's nine
/// combinations need not all be listed: an unlisted one is reported when
/// the check answers it).
fn option_is_reachable(check: &Check, key: &str) -> bool {
    !matches!(check, Check::ConditioningTrend(_)) || key == "rank_deficient"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_exercises_parse_and_cover_every_kind() {
        let set = ExerciseSet::parse(EXERCISES_MD).unwrap_or_else(|e| panic!("{e}"));
        assert!(set.exercises.len() >= 12, "{} exercises", set.exercises.len());
        for kind in AnswerKind::ALL {
            assert!(set.exercises.iter().any(|e| e.kind == kind), "no exercise of kind {}", kind.name());
        }
    }

    #[test]
    fn bad_files_name_the_line() {
        let ok = "## T\nid: t\nstate: trial=trial1\nkind: number\ntolerance: 0\ncheck: zero_singular_values(planar)\nhint: h\n\nQ?\n\nreveal: R.\n";
        assert!(ExerciseSet::parse(ok).is_ok(), "{:?}", ExerciseSet::parse(ok));
        let cases = [
            (ok.replace("kind: number", "kind: essay"), "line 4: kind `essay`"),
            (ok.replace("(planar)", "(tall)"), "line 6: check: `tall`"),
            (ok.replace("tolerance: 0\n", ""), "a number exercise needs `tolerance:`"),
            (ok.replace("trial=trial1", "trial=nope"), "line 3: state:"),
            (ok.replace("kind: number", "kind: option"), "the check answers the kind `number`"),
            (ok.replace("check: zero_singular_values(planar)", "check: frobnicate"), "unknown check `frobnicate`"),
            (ok.replace("id: t", "id: a b"), "id `a b`"),
            (format!("{ok}{ok}"), "used twice"),
            (ok.replace("reveal: R.\n", ""), "needs a question and a `reveal:`"),
        ];
        for (text, want) in cases {
            let e = ExerciseSet::parse(&text).unwrap_err();
            assert!(e.contains(want), "`{e}` lacks `{want}`");
        }
        let option = "## O\nid: o\nstate: trial=trial1\nkind: option\noption: same = s\noption: different = d\ncheck: scaling_changes_fit\nhint: h\n\nQ?\n\nreveal: R.\n";
        let e = ExerciseSet::parse(option).unwrap_err();
        assert!(e.contains("no option for the answer `rank_deficient`"), "{e}");
        let e = ExerciseSet::parse(&option.replace("different = d", "bigger = b")).unwrap_err();
        assert!(e.contains("line 6: option `bigger`"), "{e}");
    }

    #[test]
    fn tolerances_accept_what_they_say() {
        let t = |s: &str| Tolerance::parse(s).unwrap();
        assert!(t("0").accepts(3.0, 3.0) && !t("0").accepts(2.0, 3.0));
        assert!(t("25%").accepts(3.9, 3.2) && !t("25%").accepts(4.1, 3.2));
        assert!(t("x2").accepts(6.0, 3.2) && !t("x2").accepts(7.0, 3.2) && !t("x2").accepts(-3.2, 3.2));
        assert!(t("0.5").accepts(1.4, 1.0) && !t("0.5").accepts(f64::NAN, 1.0));
        assert!(
            Tolerance::parse("x0.5").is_none() && Tolerance::parse("-1").is_none() && Tolerance::parse("%").is_none()
        );
    }
}

/// How many arguments a check takes in parentheses.
fn arguments(check: &Check) -> usize {
    match check {
        Check::ZeroSingularValues(_) | Check::KappaBelow(_) => 1,
        Check::ArrowDirection(_) | Check::CompareSignificant(_) | Check::Section36Claims(_) => 1,
        Check::ExtremalFactor(_) | Check::KappaWithJointRange(_) | Check::DhOffsetJump(_) => 1,
        Check::ConditioningTrend(_) | Check::McSpreadRatio(..) => 3,
        _ => 0,
    }
}

/// A share from 0 (open) to 1, a check's argument.
fn share(a: Option<&str>) -> Result<f64, String> {
    let a = a.ok_or("a share from 0 to 1 is missing")?;
    a.parse::<f64>().ok().filter(|s| *s > 0.0 && *s <= 1.0).ok_or(format!("`{a}` is not a share from 0 to 1"))
}
