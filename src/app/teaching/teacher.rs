//! The teacher view's logic: many students' class records read at once,
//! checked (an edited file, another class, a late one, a name twice), and
//! summed per exercise (right at the first try, hints, wrong answers ranked
//! by how common they are) and per student (score). Exports CSV. The
//! window is `app/teacher_window.rs`.

use serde::Serialize;

use super::class::{record_checksum, scores, ClassRecord, RECORD_KIND};
use super::exercises::ExerciseSet;

/// Whether bytes are a class record (a file dropped on the app).
pub fn is_class_record(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(200)];
    bytes.first().is_some_and(|b| *b == b'{') && head.windows(RECORD_KIND.len()).any(|w| w == RECORD_KIND.as_bytes())
}

/// A student's file as read.
#[derive(Debug, Clone)]
pub struct LoadedRecord {
    pub file: String,
    pub record: ClassRecord,
    /// The checksum does not match the content: edited by hand.
    pub edited: bool,
}

/// One exercise over the class.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExerciseRow {
    pub id: String,
    pub title: String,
    /// Students who answered it at least once.
    pub answered: usize,
    pub first_try_right: usize,
    /// `first_try_right / answered` (0 when none answered).
    pub first_try_share: f64,
    pub hinted: usize,
    pub revealed_first: usize,
    /// Wrong answers and how many students gave each, most common first.
    pub wrong_answers: Vec<(String, usize)>,
}

/// One student.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudentRow {
    pub student: String,
    pub file: String,
    pub score: usize,
    pub out_of: usize,
    /// Why the teacher should look again (empty: nothing).
    pub flags: Vec<String>,
}

/// The teacher view's state: the files read, and those refused.
#[derive(Debug, Default)]
pub struct TeacherView {
    pub open: bool,
    pub loaded: Vec<LoadedRecord>,
    /// One message per file that could not be read (named).
    pub errors: Vec<String>,
}

/// A file's line and column in a serde_json error.
fn at(file: &str, e: &serde_json::Error) -> String {
    format!("{file}:{}:{}: not a fingercal class record: {e}", e.line(), e.column())
}

impl TeacherView {
    /// Reads one student's file; a second file of the same name replaces
    /// the first. A bad file is refused by name, the others stay.
    pub fn add(&mut self, file: &str, bytes: &[u8]) -> Result<(), String> {
        let result = std::str::from_utf8(bytes)
            .map_err(|_| format!("{file}: not a text file"))
            .and_then(|text| serde_json::from_str::<ClassRecord>(text).map_err(|e| at(file, &e)));
        let record = match result {
            Ok(r) => r,
            Err(e) => {
                self.errors.push(e.clone());
                return Err(e);
            }
        };
        let edited = record_checksum(&record) != record.checksum;
        self.loaded.retain(|l| l.file != file);
        self.loaded.push(LoadedRecord { file: file.to_string(), record, edited });
        self.open = true;
        Ok(())
    }

    pub fn clear(&mut self) {
        self.loaded.clear();
        self.errors.clear();
    }

    /// The class the files are of: the code and set most of them share.
    fn class(&self) -> Option<&super::class::ClassLink> {
        let mut counts: Vec<(&super::class::ClassLink, usize)> = Vec::new();
        for l in &self.loaded {
            match counts.iter_mut().find(|(c, _)| *c == &l.record.class) {
                Some((_, n)) => *n += 1,
                None => counts.push((&l.record.class, 1)),
            }
        }
        counts.into_iter().max_by_key(|(_, n)| *n).map(|(c, _)| c)
    }

    /// Per exercise, in the class's order (unflagged files and flagged alike:
    /// the flags say which to doubt).
    pub fn exercise_rows(&self) -> Vec<ExerciseRow> {
        let Some(class) = self.class() else { return Vec::new() };
        let set = ExerciseSet::builtin();
        class
            .set
            .iter()
            .map(|id| {
                let records: Vec<_> = self.loaded.iter().filter_map(|l| l.record.records.get(id)).collect();
                let answered = records.iter().filter(|r| r.tries > 0).count();
                let first_try_right = records.iter().filter(|r| r.tries_to_correct == Some(1)).count();
                let mut wrong: Vec<(String, usize)> = Vec::new();
                for r in &records {
                    let mut own: Vec<&String> = r.wrong_answers.iter().collect();
                    own.sort();
                    own.dedup();
                    for a in own {
                        match wrong.iter_mut().find(|(w, _)| w == a) {
                            Some((_, n)) => *n += 1,
                            None => wrong.push((a.clone(), 1)),
                        }
                    }
                }
                wrong.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
                ExerciseRow {
                    id: id.clone(),
                    title: set.position(id).map_or(id.clone(), |k| set.exercises[k].title.clone()),
                    answered,
                    first_try_right,
                    first_try_share: if answered == 0 { 0.0 } else { first_try_right as f64 / answered as f64 },
                    hinted: records.iter().filter(|r| r.hinted).count(),
                    revealed_first: records.iter().filter(|r| r.revealed_first).count(),
                    wrong_answers: wrong,
                }
            })
            .collect()
    }

    /// Per student, in the order the files came, with what to doubt.
    pub fn student_rows(&self) -> Vec<StudentRow> {
        let class = self.class();
        self.loaded
            .iter()
            .map(|l| {
                let r = &l.record;
                let mut flags = Vec::new();
                if l.edited {
                    flags.push("edited: its checksum does not match its content".to_string());
                }
                if class.is_some_and(|c| c != &r.class) {
                    flags.push(format!("another class (code {}, {} exercises)", r.class.code, r.class.set.len()));
                }
                if r.late {
                    flags.push(format!("late: exported {}", r.exported));
                }
                let same = self.loaded.iter().filter(|o| o.record.student.to_lowercase() == r.student.to_lowercase());
                if same.count() > 1 {
                    flags.push("the same name in another file".into());
                }
                // The score is recounted from the records: a score edited alone shows too.
                let score = r.records.values().filter(|x| scores(x, r.class.first_counts)).count();
                if score != r.score && !l.edited {
                    flags.push(format!("its score says {}, its answers {score}", r.score));
                }
                StudentRow { student: r.student.clone(), file: l.file.clone(), score, out_of: r.out_of, flags }
            })
            .collect()
    }

    /// `{exercises: [...], students: [...], errors: [...]}` (the JS API).
    pub fn to_json(&self) -> String {
        serde_json::json!({
            "class": self.class().map(|c| &c.code),
            "exercises": self.exercise_rows(),
            "students": self.student_rows(),
            "errors": self.errors,
        })
        .to_string()
    }

    /// One row per student and exercise, with the student's score and flags.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        let _ = w.write_record([
            "student",
            "file",
            "score",
            "out_of",
            "flags",
            "exercise",
            "tries",
            "first_answer",
            "first_try_right",
            "right",
            "hinted",
            "revealed_first",
            "wrong_answers",
        ]);
        let students = self.student_rows();
        for (l, s) in self.loaded.iter().zip(&students) {
            for (id, r) in &l.record.records {
                let yes = |b: bool| if b { "1" } else { "0" };
                let _ = w.write_record([
                    s.student.as_str(),
                    s.file.as_str(),
                    &s.score.to_string(),
                    &s.out_of.to_string(),
                    &s.flags.join("; "),
                    id,
                    &r.tries.to_string(),
                    &r.first_answer,
                    yes(r.tries_to_correct == Some(1)),
                    yes(r.correct),
                    yes(r.hinted),
                    yes(r.revealed_first),
                    &r.wrong_answers.join(" | "),
                ]);
            }
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }
}
