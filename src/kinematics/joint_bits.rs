//! Joint values remembered by their bits: the key of a memo whose answer
//! must be exactly what recomputing would give (signed zeros and NaN are
//! told apart, as the arithmetic tells them apart).

/// The bits of one joint vector (empty until set).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct JointBits(Vec<u64>);

impl JointBits {
    /// Whether `q` has exactly these bits.
    #[inline]
    pub fn is(&self, q: &[f64]) -> bool {
        self.0.len() == q.len() && self.0.iter().zip(q).all(|(b, v)| *b == v.to_bits())
    }

    /// Remembers `q` (reusing the buffer).
    #[inline]
    pub fn set(&mut self, q: &[f64]) {
        self.0.clear();
        self.0.extend(q.iter().map(|v| v.to_bits()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_same_bits_match() {
        let mut k = JointBits::default();
        assert!(!k.is(&[0.0]));
        k.set(&[0.0, 1.5]);
        assert!(k.is(&[0.0, 1.5]));
        assert!(!k.is(&[-0.0, 1.5]), "a signed zero is another key");
        assert!(!k.is(&[0.0]), "another length is another key");
        k.set(&[f64::NAN]);
        assert!(k.is(&[f64::NAN]));
    }
}
