//! Simulated digital inputs for the dry run. Without a script, `WAIT IN`
//! gets the awaited state at once and `IF IN` reads OFF. A script (text,
//! one change per line: `TIME IN N ON|OFF`, `;` or `#` comments) sets the
//! state of input N from TIME seconds into the run.

/// Scripted input changes, sorted by time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Inputs {
    changes: Vec<(f64, u32, bool)>,
}

impl Inputs {
    /// Parses a script; errors carry the line number.
    pub fn parse(text: &str) -> Result<Inputs, String> {
        let mut changes = Vec::new();
        for (n, raw) in text.lines().enumerate() {
            let line = raw.split([';', '#']).next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let w: Vec<&str> = line.split_whitespace().collect();
            let bad = || format!("line {}: expected `TIME IN N ON|OFF` (e.g. `2.5 IN 3 ON`), found `{line}`", n + 1);
            if w.len() != 4 || !w[1].eq_ignore_ascii_case("IN") {
                return Err(bad());
            }
            let t: f64 = w[0].parse().ok().filter(|t: &f64| t.is_finite() && *t >= 0.0).ok_or_else(bad)?;
            let input: u32 = w[2].parse().ok().filter(|i| (1..=64).contains(i)).ok_or_else(bad)?;
            let on = match w[3].to_ascii_uppercase().as_str() {
                "ON" => true,
                "OFF" => false,
                _ => return Err(bad()),
            };
            changes.push((t, input, on));
        }
        changes.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Inputs { changes })
    }

    /// True when input `n` is scripted at all.
    pub fn scripted(&self, n: u32) -> bool {
        self.changes.iter().any(|c| c.1 == n)
    }

    /// State of input `n` at time `t` (OFF before its first change).
    pub fn state(&self, n: u32, t: f64) -> bool {
        self.changes.iter().rev().find(|c| c.1 == n && c.0 <= t).is_some_and(|c| c.2)
    }

    /// Seconds from `t` until input `n` is `on` (0 if it is already);
    /// None if that never happens. Unscripted inputs arrive at once.
    pub fn wait(&self, n: u32, on: bool, t: f64) -> Option<f64> {
        if !self.scripted(n) || self.state(n, t) == on {
            return Some(0.0);
        }
        self.changes.iter().find(|c| c.1 == n && c.0 > t && c.2 == on).map(|c| c.0 - t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripted_waits() {
        let i = Inputs::parse("; part sensor\n2 IN 3 ON\n5 in 3 off\n").unwrap();
        assert_eq!(i.wait(3, true, 0.0), Some(2.0));
        assert_eq!(i.wait(3, false, 3.0), Some(2.0));
        assert_eq!(i.wait(3, true, 6.0), None);
        assert_eq!(i.wait(4, true, 0.0), Some(0.0));
        assert!(i.state(3, 2.5));
        assert!(Inputs::parse("2 OUT 3 ON").is_err());
    }
}
