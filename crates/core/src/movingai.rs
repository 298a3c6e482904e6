//! Parsers for the Moving AI Lab grid benchmark formats
//! (movingai.com/benchmarks/formats.html; N. R. Sturtevant, "Benchmarks for
//! Grid-Based Pathfinding", IEEE TCIAIG 4(2), 2012). Pure: text in, data out.
//!
//! `.map`: a header `type octile` / `height H` / `width W` / `map`, then H rows
//! of W characters. `.`, `G` and `S` are passable, everything else (`@`, `O`,
//! `T`, `W`, …) blocked. Row y becomes grid row j = y and column x grid column
//! i = x, origin (0, 0), resolution 1 — no flip: lengths do not depend on it,
//! and cell (x, y) has centre (x + 0.5, y + 0.5). CRLF line endings, a missing
//! final newline and trailing blank lines are accepted.
//!
//! `.scen`: `version 1` (or `version 1.0`) then tab-separated lines
//! `bucket map width height start_x start_y goal_x goal_y optimal_length`.

use crate::grid::{Cell, OccupancyGrid};
use crate::map::MAX_CELLS;

/// Why a Moving AI file was rejected. `line` is 1-based.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MovingAiError {
    #[error("line {line}: {reason}")]
    Header { line: usize, reason: String },
    #[error("line {line}: map row has {got} characters, expected width {expected}")]
    RowWidth {
        line: usize,
        got: usize,
        expected: usize,
    },
    #[error("the map has {got} rows, expected height {expected}")]
    RowCount { got: usize, expected: usize },
    #[error("line {line}: {reason}")]
    Scenario { line: usize, reason: String },
}

/// Whether `text` looks like a Moving AI `.map` file (starts with `type octile`).
pub fn is_map_text(text: &str) -> bool {
    text.trim_start().starts_with("type octile")
}

/// Whether a map character is passable (`.`, `G`, `S`).
#[inline]
pub fn is_passable(c: u8) -> bool {
    matches!(c, b'.' | b'G' | b'S')
}

fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .enumerate()
        .map(|(k, l)| (k + 1, l))
}

/// Parses a `.map` file into an occupancy grid (occupied = blocked).
pub fn parse_map(text: &str) -> Result<OccupancyGrid, MovingAiError> {
    let mut it = lines(text);
    let mut header = |expect: &str| -> Result<(usize, String), MovingAiError> {
        match it.next() {
            Some((line, l)) => {
                let mut parts = l.split_whitespace();
                if parts.next() != Some(expect) {
                    return Err(MovingAiError::Header {
                        line,
                        reason: format!("expected `{expect} …`, got {l:?}"),
                    });
                }
                Ok((line, parts.collect::<Vec<_>>().join(" ")))
            }
            None => Err(MovingAiError::Header {
                line: 0,
                reason: format!("missing `{expect}` header line"),
            }),
        }
    };
    let (line, kind) = header("type")?;
    if kind != "octile" {
        return Err(MovingAiError::Header {
            line,
            reason: format!("unsupported map type {kind:?} (only octile)"),
        });
    }
    let dim = |(line, v): (usize, String), what: &str| -> Result<usize, MovingAiError> {
        match v.parse::<usize>() {
            Ok(n) if n > 0 => Ok(n),
            _ => Err(MovingAiError::Header {
                line,
                reason: format!("{what} must be a positive integer, got {v:?}"),
            }),
        }
    };
    let height = dim(header("height")?, "height")?;
    let width = dim(header("width")?, "width")?;
    let (line, rest) = header("map")?;
    if !rest.is_empty() {
        return Err(MovingAiError::Header {
            line,
            reason: "expected `map`".into(),
        });
    }
    // Check the size before allocating: a header may promise any size.
    let cells = width.checked_mul(height).filter(|&n| n as u64 <= MAX_CELLS);
    let Some(cells) = cells else {
        return Err(MovingAiError::Header {
            line,
            reason: format!("a {width} × {height} map has more than {MAX_CELLS} cells"),
        });
    };
    if text.len() < cells {
        return Err(MovingAiError::Header {
            line,
            reason: format!(
                "a {width} × {height} map needs {cells} map characters, the file has {} bytes",
                text.len()
            ),
        });
    }
    let mut grid = OccupancyGrid::new(width, height, crate::Point::new(0.0, 0.0), 1.0);
    let mut rows = 0usize;
    for (line, l) in it {
        if l.is_empty() {
            continue;
        }
        if rows == height {
            return Err(MovingAiError::RowCount {
                got: rows + 1,
                expected: height,
            });
        }
        let bytes = l.as_bytes();
        if bytes.len() != width {
            return Err(MovingAiError::RowWidth {
                line,
                got: bytes.len(),
                expected: width,
            });
        }
        for (x, &c) in bytes.iter().enumerate() {
            if !is_passable(c) {
                grid.set(x, rows, true);
            }
        }
        rows += 1;
    }
    if rows != height {
        return Err(MovingAiError::RowCount {
            got: rows,
            expected: height,
        });
    }
    Ok(grid)
}

/// One benchmark problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub bucket: u32,
    /// The map column as written (a path in version-1 files, a bare name in newer ones).
    pub map: String,
    pub map_width: usize,
    pub map_height: usize,
    /// Start cell (x = column = i, y = row = j).
    pub start: Cell,
    pub goal: Cell,
    /// Optimal octile length (no corner cutting).
    pub optimal_length: f64,
    /// Decimals printed in the optimal length: 8 in current-format files,
    /// fewer (about 6 significant digits) in version-1 files.
    pub length_decimals: u8,
}

impl Scenario {
    /// Whether `length` matches the reference within the printing precision:
    /// |L − Lref| ≤ 1e-7·Lref for 8-decimal files, ≤ 1e-5·Lref + 1e-6 otherwise.
    pub fn length_matches(&self, length: f64) -> bool {
        (length - self.optimal_length).abs() <= self.tolerance()
    }

    /// The absolute tolerance used by [`Scenario::length_matches`].
    pub fn tolerance(&self) -> f64 {
        if self.length_decimals >= 8 {
            1e-7 * self.optimal_length.max(1.0)
        } else {
            1e-5 * self.optimal_length + 1e-6
        }
    }
}

/// Parses a `.scen` file.
pub fn parse_scen(text: &str) -> Result<Vec<Scenario>, MovingAiError> {
    let mut it = lines(text).filter(|(_, l)| !l.trim().is_empty());
    match it.next() {
        Some((_, l)) if l.split_whitespace().next() == Some("version") => {}
        Some((line, l)) => {
            return Err(MovingAiError::Header {
                line,
                reason: format!("expected `version …`, got {l:?}"),
            })
        }
        None => {
            return Err(MovingAiError::Header {
                line: 0,
                reason: "empty scenario file".into(),
            })
        }
    }
    let mut out = Vec::new();
    for (line, l) in it {
        let f: Vec<&str> = l.split('\t').map(str::trim).collect();
        if f.len() != 9 {
            return Err(MovingAiError::Scenario {
                line,
                reason: format!("expected 9 tab-separated fields, got {}", f.len()),
            });
        }
        let int = |k: usize, what: &str| -> Result<u32, MovingAiError> {
            f[k].parse::<u32>().map_err(|_| MovingAiError::Scenario {
                line,
                reason: format!("{what} must be a non-negative integer, got {:?}", f[k]),
            })
        };
        let optimal_length: f64 = f[8].parse().map_err(|_| MovingAiError::Scenario {
            line,
            reason: format!("optimal_length must be a number, got {:?}", f[8]),
        })?;
        if !optimal_length.is_finite() || optimal_length < 0.0 {
            return Err(MovingAiError::Scenario {
                line,
                reason: format!("optimal_length must be finite and ≥ 0, got {}", f[8]),
            });
        }
        let length_decimals = f[8].split_once('.').map_or(0, |(_, d)| d.len()) as u8;
        let s = Scenario {
            bucket: int(0, "bucket")?,
            map: f[1].to_string(),
            map_width: int(2, "map_width")? as usize,
            map_height: int(3, "map_height")? as usize,
            start: Cell::new(int(4, "start_x")?, int(5, "start_y")?),
            goal: Cell::new(int(6, "goal_x")?, int(7, "goal_y")?),
            optimal_length,
            length_decimals,
        };
        for (c, what) in [(s.start, "start"), (s.goal, "goal")] {
            if c.i as usize >= s.map_width || c.j as usize >= s.map_height {
                return Err(MovingAiError::Scenario {
                    line,
                    reason: format!(
                        "{what} ({}, {}) lies outside the {}x{} map",
                        c.i, c.j, s.map_width, s.map_height
                    ),
                });
            }
        }
        out.push(s);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAP: &str = "type octile\r\nheight 2\r\nwidth 3\r\nmap\r\n.@T\r\nGS.";

    #[test]
    fn rejects_a_header_promising_more_cells_than_the_file_or_a_search_holds() {
        let huge = "type octile\nheight 100000\nwidth 100000\nmap\n....\n";
        let e = parse_map(huge).unwrap_err().to_string();
        assert!(e.contains("more than"), "{e}");
        let short = "type octile\nheight 1000\nwidth 1000\nmap\n....\n";
        let e = parse_map(short).unwrap_err().to_string();
        assert!(e.contains("needs 1000000 map characters"), "{e}");
    }

    #[test]
    fn parses_crlf_map_without_final_newline() {
        let g = parse_map(MAP).unwrap();
        assert_eq!((g.width(), g.height()), (3, 2));
        assert!(!g.is_occupied(0, 0));
        assert!(g.is_occupied(1, 0) && g.is_occupied(2, 0));
        assert!(!g.is_occupied(0, 1) && !g.is_occupied(1, 1) && !g.is_occupied(2, 1));
        assert!(is_map_text(MAP));
    }

    #[test]
    fn rejects_short_row_and_missing_rows() {
        let short = "type octile\nheight 2\nwidth 3\nmap\n..\n...\n";
        assert!(matches!(
            parse_map(short),
            Err(MovingAiError::RowWidth {
                line: 5,
                got: 2,
                ..
            })
        ));
        let missing = "type octile\nheight 3\nwidth 3\nmap\n...\n...\n";
        assert!(matches!(
            parse_map(missing),
            Err(MovingAiError::RowCount {
                got: 2,
                expected: 3
            })
        ));
        assert!(matches!(
            parse_map("type tile\n"),
            Err(MovingAiError::Header { line: 1, .. })
        ));
    }

    #[test]
    fn parses_scenarios_and_skips_trailing_blank_lines() {
        let text = "version 1\n0\tmaps/x.map\t3\t2\t0\t0\t2\t1\t2.41421356\n1\tx.map\t3\t2\t0\t1\t2\t1\t2\n\n\n";
        let s = parse_scen(text).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].goal, Cell::new(2, 1));
        assert_eq!(s[0].length_decimals, 8);
        assert!(s[0].length_matches(1.0 + std::f64::consts::SQRT_2));
        assert!(!s[0].length_matches(2.4143));
        assert!(matches!(
            parse_scen("version 1\n0\tm\t3\t2\t5\t0\t2\t1\t2\n"),
            Err(MovingAiError::Scenario { line: 2, .. })
        ));
    }
}
