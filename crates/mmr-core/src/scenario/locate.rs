//! Line and column of a field path in YAML text, so semantic errors found after parsing
//! (a non-convex obstacle, a start inside an obstacle) can point at the source like parse
//! errors do.

use std::collections::HashMap;
use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser};
use yaml_rust2::scanner::Marker;

enum Frame {
    Map { key: Option<String> },
    Seq { index: usize },
}

#[derive(Default)]
struct Locator {
    stack: Vec<Frame>,
    found: HashMap<String, (usize, usize)>,
}

impl Locator {
    fn path(&self) -> String {
        let mut p = String::new();
        for f in &self.stack {
            match f {
                Frame::Map { key: Some(k) } => {
                    if !p.is_empty() {
                        p.push('.');
                    }
                    p.push_str(k);
                }
                Frame::Map { key: None } => {}
                Frame::Seq { index } => p.push_str(&format!("[{index}]")),
            }
        }
        p
    }

    fn record(&mut self, mark: Marker) {
        let path = self.path();
        self.found
            .entry(path)
            .or_insert((mark.line(), mark.col() + 1));
    }

    fn value_done(&mut self) {
        match self.stack.last_mut() {
            Some(Frame::Map { key }) => *key = None,
            Some(Frame::Seq { index }) => *index += 1,
            None => {}
        }
    }

    fn expecting_key(&self) -> bool {
        matches!(self.stack.last(), Some(Frame::Map { key: None }))
    }
}

impl MarkedEventReceiver for Locator {
    fn on_event(&mut self, ev: Event, mark: Marker) {
        match ev {
            Event::Scalar(s, ..) => {
                if self.expecting_key() {
                    if let Some(Frame::Map { key }) = self.stack.last_mut() {
                        *key = Some(s);
                    }
                    self.record(mark);
                } else {
                    self.record(mark);
                    self.value_done();
                }
            }
            Event::Alias(_) => {
                self.record(mark);
                self.value_done();
            }
            Event::SequenceStart(..) => {
                self.record(mark);
                self.stack.push(Frame::Seq { index: 0 });
            }
            Event::MappingStart(..) => {
                self.record(mark);
                self.stack.push(Frame::Map { key: None });
            }
            Event::SequenceEnd | Event::MappingEnd => {
                self.stack.pop();
                self.value_done();
            }
            _ => {}
        }
    }
}

/// 1-based `(line, column)` where the value at `path` (e.g. `world.obstacles[2]`) starts,
/// or of its nearest located parent; `None` if the text cannot be scanned.
pub(crate) fn locate(text: &str, path: &str) -> Option<(usize, usize)> {
    let mut locator = Locator::default();
    let mut parser = Parser::new_from_str(text);
    parser.load(&mut locator, false).ok()?;
    let mut p = path.to_string();
    loop {
        if let Some(&loc) = locator.found.get(&p) {
            return Some(loc);
        }
        let cut = p.rfind(['.', '['])?;
        p.truncate(cut);
    }
}

#[cfg(test)]
mod tests {
    use super::locate;

    #[test]
    fn finds_nested_sequence_entries() {
        let text = "world:\n  bounds: [0, 0, 1, 1]\n  obstacles:\n    - [[0, 0], [1, 0], [0, 1]]\n    - [[2, 2], [3, 2], [2, 3]]\n";
        assert_eq!(locate(text, "world.obstacles[1]"), Some((5, 7)));
        assert_eq!(locate(text, "world.bounds"), Some((2, 3)));
        assert_eq!(locate(text, "world.obstacles[1][7]"), Some((5, 7)));
    }
}
