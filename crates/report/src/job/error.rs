//! Why a job's page could not be made.

/// Why a job's page could not be made: its plan, its program or a chart.
#[derive(Debug, thiserror::Error)]
pub enum PageError {
    /// A pick-and-place task cannot be planned.
    #[error("{0}")]
    Plan(#[from] planning::pick_place::PlanError),
    /// A chain arm's pick-and-place task cannot be planned.
    #[error("{0}")]
    ChainPlan(#[from] planning::chain_pick_place::ChainPickError),
    /// A chain arm's weld cannot be planned.
    #[error("{0}")]
    ChainWeld(#[from] planning::chain_weld::ChainWeldError),
    /// A weld cannot be planned.
    #[error("{0}")]
    Weld(#[from] planning::weld::plan::WeldError),
    /// The program is invalid or cannot be written.
    #[error("{0}")]
    Program(#[from] program::ProgramError),
    /// The animation's options do not suit the program (the playback speed).
    #[error("{0}")]
    Speed(String),
    /// A chart, the animation or the page could not be drawn or written.
    #[error("{0}")]
    Report(#[from] crate::error::ReportError),
}
