//! placeholder replaced below
pub fn plot_plan_svg() -> String {
    String::new()
}
