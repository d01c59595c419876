//! The studio's panels: tapes and ports, calibration, the VCR transport with its
//! timeline, the takes with their export buttons, the inspected joint, and a character's
//! bone map. Each shows plain data and returns what the user asked for; nothing here
//! touches the ECS. One file a panel (or a pair that shares a job); all are used from
//! here, as `console::panels::…`.

mod bone_map;
mod joint;
mod suit;
mod suit_folder;
mod take_list;
mod transport;

pub use bone_map::{bone_map_panel, BoneMapAction};
pub use joint::{joint_panel, JointValues, JointView};
pub use suit::{calibration_panel, tapes_panel, CalibrationAction, CalibrationPhase};
pub use suit_folder::{
    suit_folder_panel, FoundTapeLine, SuitFolderAction, SuitFolderForm, SuitFolderView,
};
pub use take_list::{takes_panel, ExportShown, TakeEntry, TakesAction};
pub use transport::{open_take_message, transport_panel, PlaybackView, TransportView};
