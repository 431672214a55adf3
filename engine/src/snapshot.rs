//! Game states as bytes, for checkpoints and for sending games to other
//! processes. A snapshot is a header (magic, format, game version), the
//! bincode encoding of the whole game, and a checksum of that encoding: a
//! state from another engine version or a damaged file is refused with a
//! reason instead of being misread. Decoding a snapshot gives back the same
//! game bit for bit, so a run continued from it is the run continued from
//! the original.

use crate::qwop::{Game, GAME_VERSION};
use std::fmt;

const MAGIC: &[u8; 8] = b"TOTTERGS";
/// Bumped whenever the encoding of a game changes.
const FORMAT: u32 = 1;

/// Why bytes are not a game state this engine can use.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SnapshotError {
    NotASnapshot,
    Format(u32),
    GameVersion(String),
    Truncated,
    Checksum,
    Decode(String),
    Inconsistent(&'static str),
}

impl fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SnapshotError::NotASnapshot => write!(f, "not a Totter game state (bad magic bytes)"),
            SnapshotError::Format(v) => write!(
                f,
                "game state format {v} is not this engine's format {FORMAT}"
            ),
            SnapshotError::GameVersion(v) => write!(
                f,
                "game state is from game version {v:?}, this engine is {GAME_VERSION:?}"
            ),
            SnapshotError::Truncated => write!(f, "game state is truncated"),
            SnapshotError::Checksum => write!(f, "game state is corrupt (checksum mismatch)"),
            SnapshotError::Decode(e) => write!(f, "game state cannot be decoded: {e}"),
            SnapshotError::Inconsistent(what) => write!(f, "game state is inconsistent: {what}"),
        }
    }
}

impl std::error::Error for SnapshotError {}

/// FNV-1a, 64 bits: enough to catch damage, not meant against forgery.
fn checksum(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Encodes a game: magic, format (u32 LE), version length (u32 LE) and
/// bytes, payload length (u64 LE), payload, checksum of the payload (u64 LE).
pub fn to_bytes(game: &Game) -> Vec<u8> {
    let payload = bincode::serialize(game).expect("a game always encodes");
    let version = GAME_VERSION.as_bytes();
    let mut out = Vec::with_capacity(payload.len() + 40 + version.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(version.len() as u32).to_le_bytes());
    out.extend_from_slice(version);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&checksum(&payload).to_le_bytes());
    out
}

/// Reads `n` bytes at `*at`, advancing it.
fn take<'a>(bytes: &'a [u8], at: &mut usize, n: usize) -> Result<&'a [u8], SnapshotError> {
    let end = at.checked_add(n).ok_or(SnapshotError::Truncated)?;
    let s = bytes.get(*at..end).ok_or(SnapshotError::Truncated)?;
    *at = end;
    Ok(s)
}

fn take_u32(bytes: &[u8], at: &mut usize) -> Result<u32, SnapshotError> {
    let s = take(bytes, at, 4)?;
    Ok(u32::from_le_bytes(s.try_into().expect("4 bytes")))
}

fn take_u64(bytes: &[u8], at: &mut usize) -> Result<u64, SnapshotError> {
    let s = take(bytes, at, 8)?;
    Ok(u64::from_le_bytes(s.try_into().expect("8 bytes")))
}

/// Decodes a game written by [`to_bytes`], checking every part of it.
pub fn from_bytes(bytes: &[u8]) -> Result<Game, SnapshotError> {
    let mut at = 0;
    if take(bytes, &mut at, MAGIC.len()).ok() != Some(MAGIC.as_slice()) {
        return Err(SnapshotError::NotASnapshot);
    }
    let format = take_u32(bytes, &mut at)?;
    if format != FORMAT {
        return Err(SnapshotError::Format(format));
    }
    let version_len = take_u32(bytes, &mut at)? as usize;
    if version_len > 64 {
        return Err(SnapshotError::Inconsistent("game version too long"));
    }
    let version = take(bytes, &mut at, version_len)?;
    if version != GAME_VERSION.as_bytes() {
        return Err(SnapshotError::GameVersion(
            String::from_utf8_lossy(version).into_owned(),
        ));
    }
    let payload_len =
        usize::try_from(take_u64(bytes, &mut at)?).map_err(|_| SnapshotError::Truncated)?;
    let payload = take(bytes, &mut at, payload_len)?;
    let sum = take_u64(bytes, &mut at)?;
    if at != bytes.len() {
        return Err(SnapshotError::Inconsistent(
            "trailing bytes after the checksum",
        ));
    }
    if checksum(payload) != sum {
        return Err(SnapshotError::Checksum);
    }
    let game: Game =
        bincode::deserialize(payload).map_err(|e| SnapshotError::Decode(e.to_string()))?;
    game.check_consistent()
        .map_err(SnapshotError::Inconsistent)?;
    Ok(game)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn played(updates: usize) -> Game {
        let mut g = Game::new();
        for u in 0..updates {
            g.update([6u8, 9, 0, 12][(u / 7) % 4]);
        }
        g
    }

    #[test]
    fn a_decoded_game_continues_bit_for_bit() {
        let mut a = played(80);
        let mut b = from_bytes(&to_bytes(&a)).unwrap();
        for u in 0..200 {
            let m = [3u8, 12, 5, 10][(u / 5) % 4];
            a.update(m);
            b.update(m);
            assert_eq!(a.state(), b.state());
            assert_eq!(a.score.to_bits(), b.score.to_bits());
            assert_eq!(a.ended, b.ended);
        }
    }

    #[test]
    fn damage_is_refused_with_a_reason() {
        let bytes = to_bytes(&played(30));
        assert_eq!(
            from_bytes(b"hello").unwrap_err(),
            SnapshotError::NotASnapshot
        );
        assert_eq!(
            from_bytes(&bytes[..bytes.len() - 3]).unwrap_err(),
            SnapshotError::Truncated
        );
        let mut flipped = bytes.clone();
        let mid = flipped.len() / 2;
        flipped[mid] ^= 0x40;
        assert_eq!(from_bytes(&flipped).unwrap_err(), SnapshotError::Checksum);
        let mut other = bytes.clone();
        other[8] = 99;
        assert_eq!(from_bytes(&other).unwrap_err(), SnapshotError::Format(99));
        let mut longer = bytes;
        longer.push(0);
        assert!(matches!(
            from_bytes(&longer).unwrap_err(),
            SnapshotError::Inconsistent(_)
        ));
    }

    /// A state changed in memory and encoded again (so its checksum is
    /// right) must be refused when it is not one a game can reach.
    fn refused(change: impl FnOnce(&mut Game)) -> String {
        let mut g = played(40);
        change(&mut g);
        match from_bytes(&to_bytes(&g)) {
            Err(SnapshotError::Inconsistent(what)) => what.to_string(),
            other => panic!("accepted or refused for another reason: {other:?}"),
        }
    }

    /// A named way to damage a game's state.
    type Craft = (&'static str, Box<dyn FnOnce(&mut Game)>);

    #[test]
    fn crafted_states_with_a_good_checksum_are_refused_with_a_reason() {
        let cases: Vec<Craft> = vec![
            (
                "iteration",
                Box::new(|g| g.world.velocity_iterations = usize::MAX),
            ),
            ("finite", Box::new(|g| g.world.bodies[5].v.x = f64::NAN)),
            (
                "finite",
                Box::new(|g| g.world.bodies[7].c.y = f64::INFINITY),
            ),
            (
                "finite",
                Box::new(|g| g.world.joints[2].motor_speed = f64::NAN),
            ),
            ("finite", Box::new(|g| g.score_time = f64::NEG_INFINITY)),
            ("missing body", Box::new(|g| g.world.joints[0].b = 99)),
            ("joint list", Box::new(|g| g.world.joints[0].b = 3)),
            (
                "not the game's",
                Box::new(|g| g.world.joints[0].local_anchor_a.x += 1.0),
            ),
            ("not the game's", Box::new(|g| g.world.bodies[9].mass = 1.0)),
            ("layout", Box::new(|g| g.layout.parts.swap(0, 1))),
            (
                "contact",
                Box::new(|g| {
                    let c = g.world.contacts[0].clone();
                    g.world.contacts.push(c);
                }),
            ),
            ("missing body", Box::new(|g| g.world.contacts[0].b = 1000)),
            (
                "manifold",
                Box::new(|g| g.world.contacts[0].manifold.count = 3),
            ),
            ("end flags", Box::new(|g| g.ended = true)),
            ("end flags", Box::new(|g| g.paused = true)),
            ("end update", Box::new(|g| g.end_update = Some(1))),
        ];
        for (expected, change) in cases {
            let what = refused(change);
            assert!(
                what.contains(expected),
                "{what:?} does not say {expected:?}"
            );
        }
    }
}
