//! Class mode, without a server: a teacher's class link (an exercise set
//! in order, a class code, a due date, "first answer counts"), the seed
//! every simulated trial of a student takes from the code and their name,
//! and the record a student exports, with a checksum over its content so
//! that a casual edit shows. The teacher view (`teacher.rs`) reads many.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::exercises::ExerciseSet;
use super::progress::ExerciseRecord;
use crate::app::session::UrlState;

/// The link's keys, in the order they are written.
pub const CLASS_KEYS: [&str; 4] = ["class", "set", "due", "first"];
/// The key a class record is known by (a file dropped on the app).
pub const RECORD_KIND: &str = "fingercal_class_record";
/// Longest class code and student name, in characters.
const MAX_CODE: usize = 40;
const MAX_NAME: usize = 60;

/// What a teacher writes into a class link.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ClassLink {
    pub code: String,
    /// Exercise ids, in the order the class meets them.
    pub set: Vec<String>,
    /// `YYYY-MM-DD`: a record exported after that day is marked late.
    pub due: Option<String>,
    /// Only an exercise right at the first try scores.
    pub first_counts: bool,
}

/// A joined class: the link and the student.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Class {
    pub link: ClassLink,
    pub student: String,
    /// From the code and the name (`class_seed`).
    pub seed: u64,
}

/// Whether `s` is a date written `YYYY-MM-DD` with a real month and day.
pub fn is_date(s: &str) -> bool {
    let b = s.as_bytes();
    if b.len() != 10 || b[4] != b'-' || b[7] != b'-' {
        return false;
    }
    let num = |r: std::ops::Range<usize>| s.get(r).and_then(|x| x.parse::<u32>().ok());
    match (num(0..4), num(5..7), num(8..10)) {
        (Some(_), Some(m), Some(d)) => (1..=12).contains(&m) && (1..=31).contains(&d),
        _ => false,
    }
}

fn clean_code(code: &str) -> Result<String, String> {
    let code = code.trim();
    if code.is_empty() {
        return Err("a class needs a code".into());
    }
    if code.chars().count() > MAX_CODE || !code.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)) {
        return Err(format!(
            "class code `{code}`: use up to {MAX_CODE} letters, digits, '-', '_' or '.' (it goes in a link)"
        ));
    }
    Ok(code.to_string())
}

/// A student's name as shown: trimmed, inner spaces as one.
pub fn clean_name(name: &str) -> Result<String, String> {
    let name = name.split_whitespace().collect::<Vec<_>>().join(" ");
    if name.is_empty() {
        return Err("type your name to join the class".into());
    }
    if name.chars().count() > MAX_NAME {
        return Err(format!("a name of at most {MAX_NAME} characters, please"));
    }
    Ok(name)
}

impl ClassLink {
    /// Checks a link's parts: a code, known exercises (each once), a date.
    pub fn new(code: &str, set: &[String], due: Option<&str>, first_counts: bool) -> Result<ClassLink, String> {
        let code = clean_code(code)?;
        let known = ExerciseSet::builtin();
        if set.is_empty() {
            return Err("a class link needs at least one exercise".into());
        }
        let mut seen = Vec::new();
        for id in set {
            if known.position(id).is_none() {
                let ids: Vec<&str> = known.exercises.iter().map(|e| e.id.as_str()).collect();
                return Err(format!("no exercise `{id}` (there are {})", ids.join(", ")));
            }
            if seen.contains(id) {
                return Err(format!("exercise `{id}` is in the set twice"));
            }
            seen.push(id.clone());
        }
        let due = due.map(str::trim).filter(|d| !d.is_empty());
        if let Some(d) = due.filter(|d| !is_date(d)) {
            return Err(format!("due date `{d}`: write it as YYYY-MM-DD"));
        }
        Ok(ClassLink { code, set: seen, due: due.map(str::to_string), first_counts })
    }

    /// Reads the class keys of a link (`class=CODE&set=a,b&due=…&first=1`);
    /// `None` when the link names no class.
    pub fn parse(text: &str) -> Option<Result<ClassLink, String>> {
        let mut parts: BTreeMap<&str, &str> = BTreeMap::new();
        for (k, v) in UrlState::pairs(text) {
            if CLASS_KEYS.contains(&k) {
                parts.insert(k, v);
            }
        }
        let code = parts.get("class")?;
        let set: Vec<String> =
            parts.get("set").map_or(Vec::new(), |s| s.split(',').filter(|x| !x.is_empty()).map(String::from).collect());
        let first = match parts.get("first").copied() {
            None | Some("0") => false,
            Some("1") => true,
            Some(v) => return Some(Err(format!("`first={v}` in the class link: 1 or 0"))),
        };
        Some(ClassLink::new(code, &set, parts.get("due").copied(), first).map_err(|e| format!("the class link: {e}")))
    }

    /// The link's class keys, for the page's hash.
    pub fn to_hash(&self) -> String {
        let mut parts = vec![format!("class={}", self.code), format!("set={}", self.set.join(","))];
        if let Some(d) = &self.due {
            parts.push(format!("due={d}"));
        }
        if self.first_counts {
            parts.push("first=1".into());
        }
        parts.join("&")
    }

    /// The exercises' indices in the built-in set, in the class's order.
    pub fn order(&self) -> Vec<usize> {
        let set = ExerciseSet::builtin();
        self.set.iter().filter_map(|id| set.position(id)).collect()
    }
}

/// FNV-1a, 64 bits: a stable hash (the same in every build and browser).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// SplitMix64's finaliser: spreads a seed's bits.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The student's seed: from the class code and the name (case and spacing
/// aside), so neighbours get different trials and a student the same ones
/// each time they open the link.
pub fn class_seed(code: &str, name: &str) -> u64 {
    let name = name.split_whitespace().collect::<Vec<_>>().join(" ").to_lowercase();
    fnv1a(format!("{}\u{1f}{name}", code.trim()).as_bytes())
}

/// The seed a simulated trial gets in class mode for the setup's own seed
/// `n`: different per student, the same for the same `n` (so that trial A
/// and `seed=1` stay one trial, and trial B another). Kept under a million
/// so that it reads well in the trial's name.
pub fn trial_seed(class: u64, n: u64) -> u64 {
    mix(class ^ mix(n)) % 999_983 + 1
}

/// The built-in samples that are simulated trials, with the seed they were
/// made with (`assets/trial1.csv`'s header: seed 1).
const SIMULATED_SAMPLES: [(&str, u64); 2] = [("trial1", 1), ("trial2", 2)];

/// An exercise's setup in class mode: every simulated trial takes the
/// student's seed. A simulated sample becomes the same simulation
/// (`sim=curl`, the paper's noise, from the initial estimate) with the
/// student's seed; `seed=N` and the Monte Carlo window's seed follow.
/// The noise-free trial and the planar arm stay: no seed changes them.
pub fn class_setup(setup: &str, class: u64) -> String {
    let sample = |s: &str| SIMULATED_SAMPLES.iter().find(|(stem, _)| *stem == s).map(|(_, n)| *n);
    let mut out: Vec<String> = Vec::new();
    let mut mc = false;
    let mut mc_seed = false;
    for (k, v) in UrlState::pairs(setup) {
        mc |= k.starts_with(super::setup::MC);
        match (k, sample(v)) {
            ("trial", Some(n)) => {
                out.push("sim=curl".into());
                out.push(format!("seed={}", trial_seed(class, n)));
            }
            ("compare", Some(n)) => out.push(format!("compare=seed:{}", trial_seed(class, n))),
            ("seed" | "mc_seed", _) => {
                mc_seed |= k == "mc_seed";
                let n = v.parse::<u64>().unwrap_or(0);
                out.push(format!("{k}={}", trial_seed(class, n)));
            }
            _ => out.push(format!("{k}={v}")),
        }
    }
    if mc && !mc_seed {
        out.push(format!("mc_seed={}", trial_seed(class, 1)));
    }
    out.join("&")
}

/// A student's class record, as exported: the class, the student, each
/// exercise's record, the score, and a checksum over all of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassRecord {
    /// The format's version; also how a dropped file is known.
    pub fingercal_class_record: u32,
    pub class: ClassLink,
    pub student: String,
    pub seed: u64,
    /// `YYYY-MM-DDTHH:MM:SSZ`, when it was exported.
    pub exported: String,
    pub late: bool,
    pub score: usize,
    pub out_of: usize,
    pub records: BTreeMap<String, ExerciseRecord>,
    /// FNV-1a of the rest, salted (`record_checksum`).
    #[serde(default)]
    pub checksum: String,
}

/// Whether a record scores: right, and at the first try where that counts.
pub fn scores(r: &ExerciseRecord, first_counts: bool) -> bool {
    if first_counts {
        r.tries_to_correct == Some(1) && !r.revealed_first
    } else {
        r.correct
    }
}

/// The checksum of a record's content (its own `checksum` left out). Not a
/// signature: anyone can recompute it, but a casual edit shows.
pub fn record_checksum(record: &ClassRecord) -> String {
    let mut bare = record.clone();
    bare.checksum.clear();
    let text = serde_json::to_string(&bare).unwrap_or_default();
    format!("fnv1a64:{:016x}", fnv1a(format!("fingercal class record\n{text}").as_bytes()))
}

impl Class {
    /// Joins a class: the name is checked, the seed made.
    pub fn join(link: ClassLink, name: &str) -> Result<Class, String> {
        let student = clean_name(name)?;
        let seed = class_seed(&link.code, &student);
        Ok(Class { link, student, seed })
    }

    /// The record to export, at time `now` (`YYYY-MM-DDTHH:MM:SSZ`).
    pub fn record(&self, records: &BTreeMap<String, ExerciseRecord>, now: &str) -> ClassRecord {
        let records: BTreeMap<String, ExerciseRecord> =
            self.link.set.iter().map(|id| (id.clone(), records.get(id).cloned().unwrap_or_default())).collect();
        let score = records.values().filter(|r| scores(r, self.link.first_counts)).count();
        let late = self.link.due.as_deref().is_some_and(|d| now.get(..10).is_some_and(|day| day > d));
        let mut record = ClassRecord {
            fingercal_class_record: 1,
            class: self.link.clone(),
            student: self.student.clone(),
            seed: self.seed,
            exported: now.to_string(),
            late,
            score,
            out_of: self.link.set.len(),
            records,
            checksum: String::new(),
        };
        record.checksum = record_checksum(&record);
        record
    }

    /// The record's file name: the class and the student.
    pub fn file_name(&self) -> String {
        let name: String =
            self.student.chars().map(|c| if c.is_alphanumeric() { c.to_ascii_lowercase() } else { '-' }).collect();
        format!("{}-{}.json", self.link.code, name)
    }
}

impl super::Teaching {
    /// Joins a class as `name`: the student's own records are parked (they
    /// come back on leaving) and the class's start empty, or as `kept` (the
    /// class records the app stored). The open exercise closes.
    pub fn join_class(
        &mut self,
        state: &mut crate::app::session::AppState,
        link: ClassLink,
        name: &str,
        kept: Option<BTreeMap<String, ExerciseRecord>>,
    ) -> Result<(), String> {
        let class = Class::join(link, name)?;
        if self.exercises.open.is_some() {
            self.close(state);
        }
        if self.class.is_none() {
            self.personal_records = Some(std::mem::take(&mut self.exercises.records));
        }
        self.exercises.records = kept.unwrap_or_default();
        self.exercises.dirty = true;
        self.class = Some(class);
        self.class_invite = None;
        Ok(())
    }

    /// Leaves the class: the student's own records come back.
    pub fn leave_class(&mut self, state: &mut crate::app::session::AppState) {
        if self.class.take().is_none() {
            return;
        }
        if self.exercises.open.is_some() {
            self.close(state);
        }
        self.exercises.records = self.personal_records.take().unwrap_or_default();
        self.exercises.dirty = true;
    }

    /// The exercises a student meets, in order: the class's set, or all.
    pub fn exercise_order(&self) -> Vec<usize> {
        match &self.class {
            Some(c) => c.link.order(),
            None => (0..ExerciseSet::builtin().exercises.len()).collect(),
        }
    }

    /// The exercise before (`-1`) or after (`+1`) exercise `k` in that order.
    pub fn neighbour(&self, k: usize, step: isize) -> Option<usize> {
        let order = self.exercise_order();
        let at = order.iter().position(|&x| x == k)?;
        order.get(at.checked_add_signed(step)?).copied()
    }

    /// An exercise's setup as this student meets it (`class_setup` in a class).
    pub fn setup_for(&self, setup: &str) -> String {
        match &self.class {
            Some(c) => class_setup(setup, c.seed),
            None => setup.to_string(),
        }
    }

    /// The class record to export, as pretty JSON (`None` outside a class).
    pub fn class_record_json(&self, now: &str) -> Option<String> {
        let record = self.class.as_ref()?.record(&self.exercises.records, now);
        serde_json::to_string_pretty(&record).ok()
    }

    /// The joined class's score: its exercises that score (`scores`).
    pub fn class_score(&self) -> Option<usize> {
        let c = self.class.as_ref()?;
        let score = |id: &String| self.exercises.records.get(id).is_some_and(|r| scores(r, c.link.first_counts));
        Some(c.link.set.iter().filter(|id| score(id)).count())
    }

    /// `{class, set, due, first_counts, student, seed, score, out_of, invite}` (the JS API).
    pub fn class_json(&self) -> String {
        let c = self.class.as_ref();
        let score = self.class_score();
        serde_json::json!({
            "class": c.map(|c| &c.link.code),
            "set": c.map(|c| &c.link.set),
            "due": c.and_then(|c| c.link.due.as_ref()),
            "first_counts": c.map(|c| c.link.first_counts),
            "student": c.map(|c| &c.student),
            "seed": c.map(|c| c.seed),
            "score": score,
            "out_of": c.map(|c| c.link.set.len()),
            "invite": self.class_invite.as_ref().map(|l| &l.code),
        })
        .to_string()
    }
}
