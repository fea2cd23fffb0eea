//! The image-level Monte Carlo of the detector (simulator + real detector).

use drillvision::detect::Method;
use drillvision::sim::Category;
use drillvision::uncertainty::detector_study::{budget_suggestion, detector_study};
use drillvision::uncertainty::vision::Budget;

#[test]
fn clean_frames_give_subpixel_noise_and_a_parsable_budget_suggestion() {
    let s = detector_study(&[Category::Clean], 3, Method::SaliencySnakeSubpixel, 7, 2).unwrap();
    assert_eq!(s.len(), 1);
    assert_eq!(s[0].failures, 0, "{s:?}");
    // The detector's clean-image accuracy is well below a pixel (spec/detector.md); the study
    // must see that, not a gross error.
    assert!(s[0].max_abs_px < 0.5, "{s:?}");
    // The suggested lines drop into the shipped budget in place of the detector inputs.
    let paper = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/budgets/paper.toml"
    ))
    .unwrap();
    let mut kept = String::new();
    for block in paper.split("\n\n") {
        if !block.contains("name = \"detector_") {
            kept.push_str(block);
            kept.push_str("\n\n");
        }
    }
    kept.push_str(&budget_suggestion(&s));
    let b = Budget::from_toml_str(&kept, "suggested.toml").unwrap();
    assert_eq!(b.inputs.len(), 30);
    // Deterministic: the same seed gives the same numbers on any thread count.
    let again = detector_study(&[Category::Clean], 3, Method::SaliencySnakeSubpixel, 7, 1).unwrap();
    assert_eq!(again, s);
}

#[test]
#[ignore = "long: 7 categories x 20 frames; run with --release --ignored"]
fn all_categories_study() {
    let s = detector_study(&Category::ALL, 20, Method::SaliencySnakeSubpixel, 1, 2).unwrap();
    for c in &s {
        println!(
            "{:<13} frames {:>3} failures {:>2} mean ({:+.4}, {:+.4}) px sd ({:.4}, {:.4}) px max {:.3} px",
            c.category, c.frames, c.failures, c.mean_px[0], c.mean_px[1], c.sd_px[0], c.sd_px[1], c.max_abs_px
        );
    }
    println!("{}", budget_suggestion(&s));
}
