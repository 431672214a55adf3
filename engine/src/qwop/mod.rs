//! The QWOP game on the engine: the world as the game builds it, the
//! per-update order of operations, the keys, the head torque and the rules.

mod layout;
mod rules;

pub use layout::{part_half_extents, JointId, PART_NAMES, TRACK_Y};

/// The scene's facts as (name, values) rows, for the bindings' `SCENE`: the
/// scale and screen, the track, the wall, the hurdle, the jump and finish
/// lines and the camera (world units unless the name says pixels).
pub fn scene_facts() -> Vec<(&'static str, Vec<f64>)> {
    use layout::*;
    vec![
        ("pixels_per_unit", vec![PIXELS_PER_UNIT]),
        ("screen_px", vec![SCREEN_WIDTH_PX, SCREEN_HEIGHT_PX]),
        ("track_y", vec![TRACK_Y]),
        (
            "track_half_extents",
            vec![TRACK_HALF_WIDTH, TRACK_HALF_HEIGHT],
        ),
        ("track_segment_width", vec![TRACK_SEGMENT_WIDTH]),
        ("track_segments", vec![TRACK_SEGMENTS as f64]),
        ("wall", WALL.to_vec()),
        ("hurdle_base", HURDLE_BASE.to_vec()),
        ("hurdle_top", HURDLE_TOP.to_vec()),
        ("jump_line_px", vec![JUMP_LINE_PX]),
        ("finish_line_px", vec![FINISH_LINE_PX]),
        ("camera_lead", vec![CAMERA_LEAD]),
        ("camera_px_range", vec![CAMERA_MIN_PX, CAMERA_MAX_PX]),
        ("camera_rise_y", vec![CAMERA_RISE_Y]),
        ("camera_y_offset_px", vec![CAMERA_Y_OFFSET_PX]),
        (
            "key_bits",
            vec![KEY_Q as f64, KEY_W as f64, KEY_O as f64, KEY_P as f64],
        ),
    ]
}
pub use rules::{Game, Status, UpdateReport};

/// Physics time of one update (seconds).
pub const PHYSICS_DT: f64 = 0.04;
/// Game clock added per update (the game's 30 Hz fixed clock).
pub const UPDATE_SECONDS: f64 = 1.0 / 30.0;
/// Key bits of a mask.
pub const KEY_Q: u8 = 8;
pub const KEY_W: u8 = 4;
pub const KEY_O: u8 = 2;
pub const KEY_P: u8 = 1;
/// The mask with the same effect as `mask`: the game gives Q priority over W
/// and O over P (Q+W acts as Q, O+P as O), and ignores other bits. The one
/// home of that rule: the keys (`rules.rs`), the prefix cache and Python's
/// `EFFECTIVE_MASKS` all read it here.
#[inline]
pub fn effective_mask(mask: u8) -> u8 {
    let mut m = mask & (KEY_Q | KEY_W | KEY_O | KEY_P);
    if m & KEY_Q != 0 {
        m &= !KEY_W;
    }
    if m & KEY_O != 0 {
        m &= !KEY_P;
    }
    m
}

/// Version of the physics and rules; bumped whenever either changes.
pub const GAME_VERSION: &str = "QWOP-v1";
