//! Text point lists (`.xyz`, `.txt`, `.csv`, `.pts`): one point a line, `x y z` first, separated by
//! whitespace or commas; further columns are ignored; `#` starts a comment; a non-numeric first
//! line is taken as a column header and skipped.

use super::{CloudBuilder, CloudError, Format, ParseLimits, ParsedCloud};

const F: Format = Format::Xyz;

/// Parse XYZ/TXT bytes.
pub fn parse(bytes: &[u8], limits: &ParseLimits) -> Result<ParsedCloud, CloudError> {
    let text = std::str::from_utf8(bytes).map_err(|e| CloudError::Syntax {
        format: F,
        line: bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1,
        reason: "not UTF-8 text".into(),
    })?;
    let mut b = CloudBuilder::new(F, bytes.len() / 24, false);
    let mut seen_data = false;
    for (ln, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut toks = line
            .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
            .filter(|t| !t.is_empty());
        let mut p = [0f64; 3];
        let mut bad = None;
        for (k, v) in p.iter_mut().enumerate() {
            match toks.next().map(|t| (t, t.parse::<f64>())) {
                Some((_, Ok(x))) => *v = x,
                Some((t, Err(_))) => {
                    bad = Some(format!("'{t}' is not a number"));
                    break;
                }
                None => {
                    bad = Some(format!("{k} values, 3 expected"));
                    break;
                }
            }
        }
        match bad {
            None => {
                seen_data = true;
                b.push(p, [0; 3], limits)?;
            }
            // A header row such as "x,y,z" before any data.
            Some(_) if !seen_data && line.chars().any(|c| c.is_ascii_alphabetic()) && ln < 4 => {}
            Some(reason) => {
                return Err(CloudError::Syntax {
                    format: F,
                    line: ln + 1,
                    reason,
                })
            }
        }
    }
    b.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whitespace_commas_comments_and_header_row() {
        let src = b"x,y,z,intensity\n1,2,3,9\n# a comment\n\n4\t5  6 # trailing\n-1e-3 2E2 nan\n";
        let p = parse(src, &ParseLimits::default()).unwrap();
        assert_eq!(p.cloud.points, vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        assert_eq!(p.dropped_non_finite, 1);
    }

    #[test]
    fn bad_lines_name_their_line_number() {
        let err = parse(b"1 2 3\n4 5\n", &ParseLimits::default()).unwrap_err();
        assert_eq!(
            err,
            CloudError::Syntax {
                format: F,
                line: 2,
                reason: "2 values, 3 expected".into()
            }
        );
        assert!(matches!(
            parse(b"1 2 3\n4 five 6\n", &ParseLimits::default()),
            Err(CloudError::Syntax { line: 2, .. })
        ));
    }

    #[test]
    fn point_limit_is_enforced() {
        let limits = ParseLimits {
            max_points: 2,
            ..ParseLimits::default()
        };
        assert!(matches!(
            parse(b"1 2 3\n1 2 3\n1 2 3\n", &limits),
            Err(CloudError::TooManyPoints { .. })
        ));
    }

    #[test]
    fn only_comments_is_no_points() {
        assert_eq!(
            parse(b"# nothing\n", &ParseLimits::default()),
            Err(CloudError::NoFinitePoints { dropped: 0 })
        );
    }
}
