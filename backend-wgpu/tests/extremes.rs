//! Issue 8 on a real device: nearest ties, huge weights and colors at `MAX_COLOR` through
//! both GPU paths. The exact path picks the documented sample at exact ties and the CPU's
//! sample everywhere; the hardware path stays bit-equal to the CPU texture-unit model
//! (lavapipe) with huge weights and extreme colors.
//!
//! The cases are `meshcolors_test_support::cases::extremes`, which the Vulkan backend runs too.

mod common;

use common::{Wgpu, gpu};
use meshcolors_test_support::cases::extremes;

#[test]
fn exact_path_ties_huge_weights_and_extreme_colors() {
    let Some(g) = gpu("exact_path_ties_huge_weights_and_extreme_colors") else {
        return;
    };
    extremes::exact_path_ties_huge_weights_and_extreme_colors(&Wgpu(g.as_ref().unwrap()));
}

#[test]
fn hardware_path_huge_weights_and_extreme_colors_match_the_model() {
    let Some(g) = gpu("hardware_path_huge_weights_and_extreme_colors_match_the_model") else {
        return;
    };
    let b = Wgpu(g.as_ref().unwrap());
    assert!(extremes::hardware_path_huge_weights_and_extreme_colors_match_the_model(&b) > 0);
}
