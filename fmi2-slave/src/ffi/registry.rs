//! The registry of live instances and FMU states: every call looks its pointer up here
//! before it dereferences anything.

use super::*;

/// What a registered address is: the registry tells an instance from an FMU state, so
/// neither can be passed where the other is expected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Instance,
    State,
}

/// Registry of live instances and FMU states (addresses), so every call can tell a valid
/// pointer from a freed or foreign one before it dereferences anything.
pub(crate) fn registry() -> &'static Mutex<HashMap<usize, Kind, BuildHasherDefault<AddressHasher>>> {
    static LIVE: OnceLock<Mutex<HashMap<usize, Kind, BuildHasherDefault<AddressHasher>>>> = OnceLock::new();
    LIVE.get_or_init(|| Mutex::new(HashMap::default()))
}

/// Addresses are already well spread; a multiply-shift is all the hashing they need.
#[derive(Default)]
pub(crate) struct AddressHasher(u64);

impl std::hash::Hasher for AddressHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 << 8 | b as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_usize(&mut self, n: usize) {
        self.0 = (n as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_right(29);
    }
}

/// Instances found live recently, so the hot path (a master calls get/set/doStep on the same
/// few instances every step) needs no lock. Entries are written under the registry lock and
/// all cleared, under the same lock, whenever an address leaves the registry: a freed (and
/// perhaps reused) address is never answered from here.
pub(crate) static RECENT: [AtomicUsize; 8] = [const { AtomicUsize::new(0) }; 8];

pub(crate) fn slot(address: usize) -> usize {
    (address >> 4) % RECENT.len()
}

pub(crate) fn is_live(p: *const c_void, kind: Kind) -> bool {
    registry()
        .lock()
        .map(|s| s.get(&(p as usize)) == Some(&kind))
        .unwrap_or(false)
}

pub(crate) fn is_instance(p: *const c_void) -> bool {
    let address = p as usize;
    if RECENT[slot(address)].load(Ordering::Acquire) == address {
        return true;
    }
    registry()
        .lock()
        .map(|s| {
            let live = s.get(&address) == Some(&Kind::Instance);
            if live {
                RECENT[slot(address)].store(address, Ordering::Release);
            }
            live
        })
        .unwrap_or(false)
}

pub(crate) fn register(p: *const c_void, kind: Kind) {
    if let Ok(mut s) = registry().lock() {
        s.insert(p as usize, kind);
    }
}

pub(crate) fn unregister(p: *const c_void, kind: Kind) -> bool {
    registry()
        .lock()
        .map(|mut s| {
            if s.get(&(p as usize)) == Some(&kind) {
                s.remove(&(p as usize));
                for entry in &RECENT {
                    entry.store(0, Ordering::Release);
                }
                true
            } else {
                false
            }
        })
        .unwrap_or(false)
}
