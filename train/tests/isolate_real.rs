//! Isolating the object in the authors' real captures, which come segmented already: no plane is
//! taken away, the object is kept nearly whole (the captures' few specks and clutter go), and
//! each mug keeps its handle. So an operator who ticks "isolate the object" on a segmented cloud
//! loses nothing the grasps need.

use tograsp_core::preprocess::{isolate, Isolation};
use tograsp_train::data::DataRoot;
use tograsp_train::handle::find_handle;

#[test]
fn isolating_a_segmented_real_capture_keeps_it_whole() {
    if tograsp_tests::shared_data("isolating_a_segmented_real_capture_keeps_it_whole").is_none() {
        return;
    }
    let captures = DataRoot::discover()
        .and_then(|root| root.real_captures())
        .expect("the real captures");
    assert_eq!(captures.len(), 12, "{captures:?}");
    let mut handles = 0;
    for path in captures {
        let cloud = tograsp_train::detect::read_cloud(&path)
            .expect("parse")
            .cloud;
        let name = path.display();
        let got = isolate(&cloud.points, &Isolation::default()).expect("isolate");
        assert!(got.planes.is_empty(), "{name}: {}", got.text());
        assert!(
            got.indices.len() * 100 >= cloud.len() * 85,
            "{name}: {}",
            got.text()
        );
        // The handle's points are the ones outside the body's circle, and a few specks apart from
        // the mug count among them (6% on mug1_real, lying under it): the handle itself must stay.
        if let Some(handle) = find_handle(&cloud.points) {
            let kept = got.indices.iter().filter(|&&i| handle.mask[i]).count();
            assert!(
                kept * 100 >= handle.count() * 90,
                "{name}: {kept} of the handle's {} points kept ({})",
                handle.count(),
                got.text()
            );
            handles += 1;
        }
    }
    assert!(handles >= 5, "the handle found on {handles} captures");
}
