//! Inputs the fuzz targets (fuzz/) found, kept as regressions. This binary counts the largest
//! single allocation, because the defects were allocations a damaged length asked for.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Largest;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged, only noting the size asked for.
unsafe impl GlobalAlloc for Largest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's layout is passed on as given.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: ptr came from System.alloc with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        // SAFETY: as for alloc and dealloc.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOC: Largest = Largest;

/// `log_reader` found a chunk whose compression-name length said 2.6 GB: the MCAP parser
/// allocated that much before reading. A 57 kB file must not ask for more than a few MB.
#[test]
fn a_huge_length_inside_a_record_allocates_nothing_of_its_size() {
    let bytes = include_bytes!("fuzz-found/log_reader_oom_chunk_compression_length.bin");
    LARGEST.store(0, Ordering::Relaxed);
    if let Ok(r) = robosoc_log::LogReader::new(std::io::Cursor::new(&bytes[..])) {
        let _ = r.count();
    }
    let largest = LARGEST.load(Ordering::Relaxed);
    assert!(largest < 8 << 20, "largest allocation {largest} bytes");
}
