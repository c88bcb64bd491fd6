//! Depth-sign configurations and how their bits are laid out.
//!
//! A configuration is an upper part `u` (6 bits) and a lower part `l` (5 bits): 64 × 32 = 2048.
//! Bit set = sign −1 (the segment's end lies farther from the camera than its start);
//! bit clear = sign +1 (towards the camera). The bits are ordered so that each joint's
//! position depends on a *prefix-like* subset that [`upper_key`] / [`lower_key`] extract
//! into a small table index.

use pointlight_skeleton::pose2d::{DepthSign, DepthSigns};
use pointlight_skeleton::{Joint, Segment, SEGMENT_COUNT};

/// Upper-body configurations (torso, shoulders, 4 arm segments).
pub(crate) const UPPER_COUNT: usize = 64;
/// Lower-body configurations (hips, 4 leg segments).
pub(crate) const LOWER_COUNT: usize = 32;
/// All sign configurations of the 11 segments.
pub const SIGN_PATTERNS: usize = UPPER_COUNT * LOWER_COUNT;

/// Segment behind each bit of `u`, lowest bit first.
pub(crate) const UPPER_BITS: [Segment; 6] = [
    Segment::Torso,
    Segment::Shoulders,
    Segment::LeftUpperArm,
    Segment::LeftForearm,
    Segment::RightUpperArm,
    Segment::RightForearm,
];
/// Segment behind each bit of `l`, lowest bit first.
pub(crate) const LOWER_BITS: [Segment; 5] =
    [Segment::Hips, Segment::LeftThigh, Segment::LeftShin, Segment::RightThigh, Segment::RightShin];

/// Mask of the torso bit in `u`: the only upper bit the lower prior term reads.
pub(crate) const TORSO_MASK: usize = 1;
/// Mask of the shoulders bit in `u`.
pub(crate) const SHOULDERS_MASK: usize = 2;
/// Mask of the hips bit in `l`.
pub(crate) const HIPS_MASK: usize = 1;

/// The 6 upper joints, in the order of their tables in [`crate::FrameCandidates`].
pub(crate) const UPPER_JOINTS: [Joint; 6] = [
    Joint::LeftShoulder,
    Joint::RightShoulder,
    Joint::LeftElbow,
    Joint::RightElbow,
    Joint::LeftWrist,
    Joint::RightWrist,
];
/// The 6 lower joints, likewise.
pub(crate) const LOWER_JOINTS: [Joint; 6] =
    [Joint::LeftHip, Joint::RightHip, Joint::LeftKnee, Joint::RightKnee, Joint::LeftAnkle, Joint::RightAnkle];

/// Index into upper joint `j`'s table: its chain's bits, torso first.
#[inline]
pub(crate) fn upper_key(j: usize, u: usize) -> usize {
    match j {
        0 | 1 => u & 3,
        2 => u & 7,
        3 => (u & 3) | ((u >> 2) & 4),
        4 => u & 15,
        _ => (u & 3) | ((u >> 2) & 12),
    }
}

/// Index into lower joint `j`'s table: its chain's bits, hips first.
#[inline]
pub(crate) fn lower_key(j: usize, l: usize) -> usize {
    match j {
        0 | 1 => l & 1,
        2 => l & 3,
        3 => (l & 1) | ((l >> 2) & 2),
        4 => l & 7,
        _ => (l & 1) | ((l >> 2) & 6),
    }
}

/// A full configuration: `upper` in 0..64, `lower` in 0..32, each bit one segment's depth sign
/// (set: its end lies farther from the camera than its start); [`SignPattern::signs`] reads them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SignPattern {
    /// Signs of the torso, shoulders and the four arm segments, one bit each.
    pub upper: usize,
    /// Signs of the hips and the four leg segments, one bit each.
    pub lower: usize,
}

impl SignPattern {
    /// Flat index `upper * 32 + lower`, the layout of every 2048-entry table.
    pub fn index(self) -> usize {
        self.upper * LOWER_COUNT + self.lower
    }

    /// Inverse of [`SignPattern::index`].
    pub fn from_index(index: usize) -> SignPattern {
        SignPattern { upper: index / LOWER_COUNT, lower: index % LOWER_COUNT }
    }

    /// The sign (+1 / −1) of every segment, in [`Segment`] order.
    pub fn signs(self) -> [i8; SEGMENT_COUNT] {
        let mut signs = [1; SEGMENT_COUNT];
        for (bit, seg) in UPPER_BITS.iter().enumerate() {
            signs[seg.index()] = bit_sign(self.upper, bit);
        }
        for (bit, seg) in LOWER_BITS.iter().enumerate() {
            signs[seg.index()] = bit_sign(self.lower, bit);
        }
        signs
    }

    /// This configuration with `segment`'s sign bit set to `bit` (1: its end farther away).
    pub(crate) fn with_sign(self, segment: Segment, bit: usize) -> SignPattern {
        let set = |word: usize, i: usize| (word & !(1 << i)) | (bit << i);
        match UPPER_BITS.iter().position(|s| *s == segment) {
            Some(i) => SignPattern { upper: set(self.upper, i), lower: self.lower },
            None => {
                let i = LOWER_BITS.iter().position(|s| *s == segment).expect("every segment has a bit");
                SignPattern { upper: self.upper, lower: set(self.lower, i) }
            }
        }
    }

    /// Inverse of [`SignPattern::signs`]; `None` if a sign is not ±1.
    pub fn from_signs(signs: &[i8; SEGMENT_COUNT]) -> Option<SignPattern> {
        let bits = |segments: &[Segment]| -> Option<usize> {
            segments.iter().enumerate().try_fold(0, |acc, (bit, seg)| match signs[seg.index()] {
                1 => Some(acc),
                -1 => Some(acc | 1 << bit),
                _ => None,
            })
        };
        Some(SignPattern { upper: bits(&UPPER_BITS)?, lower: bits(&LOWER_BITS)? })
    }
}

/// Depth signs fixed by hand in one frame ([`pose2d::Frame::depth_signs`]), as the bits they
/// force in a [`SignPattern`].
///
/// [`pose2d::Frame::depth_signs`]: pointlight_skeleton::pose2d::Frame::depth_signs
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FixedSigns {
    mask: SignPattern,
    bits: SignPattern,
}

impl FixedSigns {
    /// Nothing fixed.
    pub const NONE: FixedSigns =
        FixedSigns { mask: SignPattern { upper: 0, lower: 0 }, bits: SignPattern { upper: 0, lower: 0 } };

    /// The bits that `signs` fix.
    pub fn new(signs: &DepthSigns) -> FixedSigns {
        Segment::ALL.iter().zip(signs).fold(FixedSigns::NONE, |fixed, (segment, sign)| match sign {
            None => fixed,
            Some(sign) => FixedSigns {
                mask: fixed.mask.with_sign(*segment, 1),
                bits: fixed.bits.with_sign(*segment, usize::from(*sign == DepthSign::Away)),
            },
        })
    }

    /// Whether no sign is fixed.
    pub fn is_empty(self) -> bool {
        self == FixedSigns::NONE
    }

    /// `config` with the fixed signs in place of its own.
    pub fn apply(self, config: SignPattern) -> SignPattern {
        SignPattern {
            upper: config.upper & !self.mask.upper | self.bits.upper,
            lower: config.lower & !self.mask.lower | self.bits.lower,
        }
    }

    /// Whether `config` has every fixed sign.
    pub fn allows(self, config: SignPattern) -> bool {
        self.apply(config) == config
    }

    /// The segments whose sign is fixed, in [`Segment`] order.
    pub fn segments(self) -> [bool; SEGMENT_COUNT] {
        Segment::ALL.map(|s| self.mask.with_sign(s, 0) != self.mask)
    }
}

fn bit_sign(bits: usize, bit: usize) -> i8 {
    if bits >> bit & 1 == 1 {
        -1
    } else {
        1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signs_round_trip_for_every_configuration() {
        for index in 0..SIGN_PATTERNS {
            let config = SignPattern::from_index(index);
            assert_eq!(config.index(), index);
            assert_eq!(SignPattern::from_signs(&config.signs()), Some(config));
        }
        assert_eq!(SignPattern { upper: 0, lower: 0 }.signs(), [1; SEGMENT_COUNT]);
        assert_eq!(SignPattern { upper: 1, lower: 0 }.signs()[Segment::Torso.index()], -1);
    }

    /// Sign bits each joint's position depends on (its table has `1 << n` rows).
    const UPPER_KEY_BITS: [u32; 6] = [2, 2, 3, 3, 4, 4];
    const LOWER_KEY_BITS: [u32; 6] = [1, 1, 2, 2, 3, 3];

    /// Brute force: a joint's key must carry exactly the bits of the segments on its chain to the root.
    #[test]
    fn keys_hold_exactly_the_chain_bits() {
        use Segment::*;
        let upper_chains: [&[Segment]; 6] = [
            &[Torso, Shoulders],
            &[Torso, Shoulders],
            &[Torso, Shoulders, LeftUpperArm],
            &[Torso, Shoulders, RightUpperArm],
            &[Torso, Shoulders, LeftUpperArm, LeftForearm],
            &[Torso, Shoulders, RightUpperArm, RightForearm],
        ];
        let lower_chains: [&[Segment]; 6] = [
            &[Hips],
            &[Hips],
            &[Hips, LeftThigh],
            &[Hips, RightThigh],
            &[Hips, LeftThigh, LeftShin],
            &[Hips, RightThigh, RightShin],
        ];
        let check = |count: usize,
                     chains: &[&[Segment]; 6],
                     key: fn(usize, usize) -> usize,
                     bits: &[u32; 6],
                     is_upper: bool| {
            for j in 0..6 {
                for a in 0..count {
                    for b in 0..count {
                        let sa = if is_upper {
                            SignPattern { upper: a, lower: 0 }
                        } else {
                            SignPattern { upper: 0, lower: a }
                        }
                        .signs();
                        let sb = if is_upper {
                            SignPattern { upper: b, lower: 0 }
                        } else {
                            SignPattern { upper: 0, lower: b }
                        }
                        .signs();
                        let same_chain = chains[j].iter().all(|s| sa[s.index()] == sb[s.index()]);
                        assert_eq!(key(j, a) == key(j, b), same_chain, "joint {j}, configs {a} {b}");
                        assert!(key(j, a) < 1 << bits[j]);
                    }
                }
            }
        };
        check(UPPER_COUNT, &upper_chains, upper_key, &UPPER_KEY_BITS, true);
        check(LOWER_COUNT, &lower_chains, lower_key, &LOWER_KEY_BITS, false);
    }

    #[test]
    fn fixed_signs_force_exactly_their_segments() {
        let mut signs: DepthSigns = [None; SEGMENT_COUNT];
        signs[Segment::RightUpperArm.index()] = Some(DepthSign::Away);
        signs[Segment::Hips.index()] = Some(DepthSign::Towards);
        let fixed = FixedSigns::new(&signs);
        assert!(!fixed.is_empty() && FixedSigns::new(&[None; SEGMENT_COUNT]).is_empty());
        let mut allowed = 0;
        for index in 0..SIGN_PATTERNS {
            let config = SignPattern::from_index(index);
            let (before, after) = (config.signs(), fixed.apply(config).signs());
            for segment in Segment::ALL {
                let want = match signs[segment.index()] {
                    Some(DepthSign::Away) => -1,
                    Some(DepthSign::Towards) => 1,
                    None => before[segment.index()],
                };
                assert_eq!(after[segment.index()], want, "{segment:?} in {index}");
            }
            assert_eq!(fixed.allows(config), before == after);
            allowed += usize::from(fixed.allows(config));
        }
        assert_eq!(allowed, SIGN_PATTERNS / 4);
        let held = fixed.segments();
        assert!(Segment::ALL.iter().all(|s| held[s.index()] == signs[s.index()].is_some()));
    }

    #[test]
    fn with_sign_sets_exactly_one_bit() {
        for segment in Segment::ALL {
            for index in [0, 1, 777, 2047] {
                let c = SignPattern::from_index(index);
                let (zero, one) = (c.with_sign(segment, 0), c.with_sign(segment, 1));
                assert_eq!((zero.index() ^ one.index()).count_ones(), 1, "{segment:?}");
                assert!(zero == c || one == c);
                assert_eq!((zero.signs()[segment.index()], one.signs()[segment.index()]), (1, -1));
            }
        }
    }
}
