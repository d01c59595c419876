//! [`Takes`]: the recording and the open take, the resource that the plugin's systems
//! run and the triggers' systems look at.

use crate::player::TakePlayer;
use crate::recorder::RawRecorder;
use bevy_ecs::resource::Resource;

/// The recording and the open take.
#[derive(Resource, Default)]
pub struct Takes {
    pub recorder: Option<RawRecorder>,
    pub player: Option<TakePlayer>,
    /// Raw recordings' poll rate, for their headers.
    pub rate_hz: f64,
    /// Offline ("record joint data"): the open take advances one frame per update,
    /// whatever the clock, and plays from the start by itself.
    pub offline: bool,
}

impl Takes {
    pub fn new(rate_hz: f64) -> Self {
        Takes {
            rate_hz,
            ..Self::default()
        }
    }

    pub fn is_recording(&self) -> bool {
        self.recorder.is_some()
    }
}
