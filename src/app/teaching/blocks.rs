//! The block format that the lesson and the exercises share: `<!-- -->`
//! comments, a `## ` heading per block, `key: value` lines of the format's
//! keys, and paragraphs of text folded into one line each (an empty line
//! ends a paragraph). A format may name a tail key (`reveal:`): its value
//! starts the block's tail text, and no key is read after it. Text before
//! the first heading (the file's title and its comment) is no block's.

/// One `key: value` line of a block.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyLine {
    /// 1-based.
    pub line: usize,
    pub key: String,
    pub value: String,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Block {
    /// The heading's line, 1-based.
    pub line: usize,
    pub title: String,
    pub keys: Vec<KeyLine>,
    /// The paragraphs before the tail key.
    pub paragraphs: Vec<String>,
    /// The paragraphs from the tail key on.
    pub tail: Vec<String>,
    in_tail: bool,
    paragraph: String,
}

impl Block {
    /// The first value of a key, with its line.
    pub fn get(&self, key: &str) -> Option<(usize, &str)> {
        self.keys.iter().find(|k| k.key == key).map(|k| (k.line, k.value.as_str()))
    }

    fn flush(&mut self) {
        let p = std::mem::take(&mut self.paragraph);
        if !p.trim().is_empty() {
            if self.in_tail { &mut self.tail } else { &mut self.paragraphs }.push(p.trim().to_string());
        }
    }
}

/// What a file in the block format may hold.
pub struct Format<'a> {
    pub keys: &'a [&'a str],
    pub tail: Option<&'a str>,
}

/// Reads the blocks of a text. Nothing here fails: what each key's value
/// means is the reader of the blocks' to check (and to name the line of).
pub fn read_blocks(text: &str, format: &Format) -> Vec<Block> {
    let mut blocks: Vec<Block> = Vec::new();
    let mut in_comment = false;
    for (n, line) in text.lines().enumerate() {
        let t = line.trim();
        if in_comment || t.starts_with("<!--") {
            in_comment = !t.contains("-->");
            continue;
        }
        if let Some(title) = t.strip_prefix("## ") {
            if let Some(b) = blocks.last_mut() {
                b.flush();
            }
            blocks.push(Block { line: n + 1, title: title.trim().to_string(), ..Block::default() });
            continue;
        }
        let Some(b) = blocks.last_mut() else { continue };
        let key = t.split_once(':').map(|(k, v)| (k.trim(), v.trim()));
        match key {
            Some((k, v)) if !b.in_tail && format.tail == Some(k) => {
                b.flush();
                b.in_tail = true;
                b.paragraph = v.to_string();
            }
            Some((k, v)) if !b.in_tail && format.keys.contains(&k) => {
                b.flush();
                b.keys.push(KeyLine { line: n + 1, key: k.to_string(), value: v.to_string() });
            }
            _ if t.is_empty() => b.flush(),
            _ => {
                if !b.paragraph.is_empty() {
                    b.paragraph.push(' ');
                }
                b.paragraph.push_str(t);
            }
        }
    }
    if let Some(b) = blocks.last_mut() {
        b.flush();
    }
    blocks
}

/// A comma-separated list, each item trimmed, empty items left out (views,
/// identified sets, a check's arguments).
pub fn comma_list(v: &str) -> Vec<&str> {
    v.split(',').map(str::trim).filter(|s| !s.is_empty()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_read_keys_paragraphs_and_the_tail() {
        let text = "# Title\nintro\n<!-- a\ncomment: no -->\n## One\nid: a\nviews: x, y\nFirst\nline.\n\nSecond.\nreveal: It\nis. id: z\n\nMore.\n## Two\nunknown: text\n";
        let f = Format { keys: &["id", "views"], tail: Some("reveal") };
        let b = read_blocks(text, &f);
        assert_eq!(b.len(), 2);
        assert_eq!((b[0].line, b[0].title.as_str()), (5, "One"));
        assert_eq!(b[0].get("views"), Some((7, "x, y")));
        assert_eq!(b[0].paragraphs, ["First line.", "Second."]);
        assert_eq!(b[0].tail, ["It is. id: z", "More."]);
        assert_eq!(b[1].paragraphs, ["unknown: text"]);
        assert_eq!(comma_list(" a, ,b ,"), ["a", "b"]);
    }
}
