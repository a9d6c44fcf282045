//! Parallel loops really use more than one thread (the decision in README "Who owns the
//! cores": one rayon pool per run, sized by `threads`).
use photonlab::ecs::par_rows;
use std::collections::HashSet;
use std::sync::Mutex;

#[test]
fn par_rows_uses_every_thread_of_the_pool() {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let seen = Mutex::new(HashSet::new());
    let mut items = vec![0u32; 64 * 4];
    pool.install(|| {
        par_rows(&mut items, 4, "test", None, |y, row, _| {
            seen.lock().unwrap().insert(std::thread::current().id());
            std::thread::sleep(std::time::Duration::from_millis(2));
            row.iter_mut().for_each(|v| *v = y as u32);
        })
    });
    assert_eq!(seen.lock().unwrap().len(), 2);
    assert!(items.chunks(4).enumerate().all(|(y, r)| r.iter().all(|&v| v == y as u32)));
}
