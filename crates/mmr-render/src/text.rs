//! Text in the figures: XML escaping, the width a label takes in DejaVu Sans (the font
//! the rasteriser is given), and line wrapping to a width, so that layouts leave room for
//! their labels and captions are never cut off at the image's edge.

/// XML-escapes text content.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Advance width of one character in DejaVu Sans, in em (rounded up from the font's
/// metrics; characters not listed count as wide ones).
fn advance_em(c: char) -> f64 {
    match c {
        'm' | 'w' | 'M' | 'W' | '%' | '—' => 1.0,
        ' ' | '.' | ',' | '\'' | '·' => 0.32,
        'i' | 'j' | 'l' | 'I' | 'J' | ':' | ';' | '|' | '!' | '/' | '\\' => 0.34,
        'f' | 't' | 'r' | '(' | ')' | '[' | ']' | '{' | '}' | '-' => 0.42,
        's' | 'c' | 'z' | '"' | '_' | '*' => 0.56,
        '0'..='9' | 'a'..='z' | 'µ' | '#' | '$' | '?' => 0.64,
        '=' | '+' | '<' | '>' | '×' | '≥' | '≤' | '~' => 0.84,
        'A'..='Z' => 0.8,
        _ => 0.84,
    }
}

/// The width `s` takes at font size `font_px` (px; an upper bound for DejaVu Sans).
pub fn width_px(s: &str, font_px: f64) -> f64 {
    s.chars().map(advance_em).sum::<f64>() * font_px
}

/// `s` broken at spaces (and after `·` separators) into lines no wider than `max_px` at
/// `font_px`; a single word wider than that keeps a line of its own.
pub fn wrap(s: &str, font_px: f64, max_px: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in s.split(' ').filter(|w| !w.is_empty()) {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if line.is_empty() || width_px(&candidate, font_px) <= max_px {
            line = candidate;
        } else {
            lines.push(std::mem::take(&mut line));
            line = word.to_string();
        }
    }
    if !line.is_empty() || lines.is_empty() {
        lines.push(line);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapped_lines_fit_and_keep_every_word() {
        let s = "t = 21.8 s · static margin 0.296 m · dynamic margin 0.177 m  (reference replay, not a simulation)";
        for max in [120.0, 250.0, 400.0, 2000.0] {
            let lines = wrap(s, 12.0, max);
            for l in &lines {
                assert!(width_px(l, 12.0) <= max || !l.contains(' '), "{l}");
            }
            assert_eq!(
                lines.join(" ").split_whitespace().collect::<Vec<_>>(),
                s.split_whitespace().collect::<Vec<_>>()
            );
        }
        assert_eq!(wrap("", 12.0, 100.0), vec![String::new()]);
    }
}
