#pragma once
// SQLite I/O error injection in the style of SQLite's own test harness
// (test_vfs / the "ioerr" loops): a VFS shim over the default VFS that counts
// every xWrite, xTruncate and xSync and fails from the k-th one on with
// SQLITE_FULL ("database or disk is full"), once (transient) or for good
// (persistent). Installed as the default VFS of the process while a FaultVfs
// object lives, so every connection the code under test opens goes through it.
#include <sqlite3.h>

#include <atomic>
#include <cstring>
#include <stdexcept>

namespace ltd::testutil {

class FaultVfs {
 public:
  FaultVfs() {
    base_ = sqlite3_vfs_find(nullptr);
    if (!base_) throw std::runtime_error("no default VFS");
    std::memset(&vfs_, 0, sizeof vfs_);
    vfs_.iVersion = 1;
    vfs_.szOsFile = static_cast<int>(sizeof(File)) + base_->szOsFile;
    vfs_.mxPathname = base_->mxPathname;
    vfs_.zName = "ltd-fault";
    vfs_.pAppData = this;
    vfs_.xOpen = &open;
    vfs_.xDelete = [](sqlite3_vfs* v, const char* p, int s) { return base(v)->xDelete(base(v), p, s); };
    vfs_.xAccess = [](sqlite3_vfs* v, const char* p, int f, int* o) {
      return base(v)->xAccess(base(v), p, f, o);
    };
    vfs_.xFullPathname = [](sqlite3_vfs* v, const char* p, int n, char* o) {
      return base(v)->xFullPathname(base(v), p, n, o);
    };
    vfs_.xDlOpen = [](sqlite3_vfs* v, const char* p) { return base(v)->xDlOpen(base(v), p); };
    vfs_.xDlError = [](sqlite3_vfs* v, int n, char* o) { base(v)->xDlError(base(v), n, o); };
    vfs_.xDlSym = [](sqlite3_vfs* v, void* h, const char* s) { return base(v)->xDlSym(base(v), h, s); };
    vfs_.xDlClose = [](sqlite3_vfs* v, void* h) { base(v)->xDlClose(base(v), h); };
    vfs_.xRandomness = [](sqlite3_vfs* v, int n, char* o) { return base(v)->xRandomness(base(v), n, o); };
    vfs_.xSleep = [](sqlite3_vfs* v, int us) { return base(v)->xSleep(base(v), us); };
    vfs_.xCurrentTime = [](sqlite3_vfs* v, double* t) { return base(v)->xCurrentTime(base(v), t); };
    vfs_.xGetLastError = [](sqlite3_vfs* v, int n, char* o) {
      return base(v)->xGetLastError ? base(v)->xGetLastError(base(v), n, o) : 0;
    };
    if (sqlite3_vfs_register(&vfs_, /*makeDflt=*/1) != SQLITE_OK)
      throw std::runtime_error("cannot register the fault VFS");
  }
  ~FaultVfs() { sqlite3_vfs_unregister(&vfs_); }
  FaultVfs(const FaultVfs&) = delete;
  FaultVfs& operator=(const FaultVfs&) = delete;

  // Fail the k-th (0-based) write/truncate/sync from now on; persistent: every
  // later one too. disarm(): no more faults.
  void arm(long k, bool persistent) {
    countdown_ = k;
    persistent_ = persistent;
    hits_ = 0;
  }
  void disarm() { countdown_ = -1; }
  long hits() const { return hits_; }  // faults injected since arm()

 private:
  struct File {
    sqlite3_file hdr;  // pMethods = our table
    FaultVfs* owner;
    sqlite3_file* real;  // follows this struct in the same allocation
  };

  static sqlite3_vfs* base(sqlite3_vfs* v) { return static_cast<FaultVfs*>(v->pAppData)->base_; }
  static File* me(sqlite3_file* f) { return reinterpret_cast<File*>(f); }
  static sqlite3_file* real(sqlite3_file* f) { return me(f)->real; }

  bool fault() {
    long c = countdown_.load();
    if (c < 0) return false;
    if (c > 0) {
      countdown_ = c - 1;
      return false;
    }
    ++hits_;
    if (!persistent_) countdown_ = -1;
    return true;
  }

  static int open(sqlite3_vfs* v, const char* name, sqlite3_file* f, int flags, int* out) {
    FaultVfs* self = static_cast<FaultVfs*>(v->pAppData);
    File* p = me(f);
    p->owner = self;
    p->real = reinterpret_cast<sqlite3_file*>(p + 1);
    p->hdr.pMethods = nullptr;
    const int rc = self->base_->xOpen(self->base_, name, p->real, flags, out);
    if (p->real->pMethods) p->hdr.pMethods = &kMethods;
    return rc;
  }

  static int close(sqlite3_file* f) {
    const int rc = real(f)->pMethods->xClose(real(f));
    return rc;
  }
  static int read(sqlite3_file* f, void* b, int n, sqlite3_int64 o) {
    return real(f)->pMethods->xRead(real(f), b, n, o);
  }
  static int write(sqlite3_file* f, const void* b, int n, sqlite3_int64 o) {
    if (me(f)->owner->fault()) return SQLITE_FULL;
    return real(f)->pMethods->xWrite(real(f), b, n, o);
  }
  static int truncate(sqlite3_file* f, sqlite3_int64 n) {
    if (me(f)->owner->fault()) return SQLITE_IOERR_TRUNCATE;
    return real(f)->pMethods->xTruncate(real(f), n);
  }
  static int sync(sqlite3_file* f, int flags) {
    if (me(f)->owner->fault()) return SQLITE_IOERR_FSYNC;
    return real(f)->pMethods->xSync(real(f), flags);
  }
  static int file_size(sqlite3_file* f, sqlite3_int64* s) {
    return real(f)->pMethods->xFileSize(real(f), s);
  }
  static int lock(sqlite3_file* f, int l) { return real(f)->pMethods->xLock(real(f), l); }
  static int unlock(sqlite3_file* f, int l) { return real(f)->pMethods->xUnlock(real(f), l); }
  static int check_lock(sqlite3_file* f, int* o) {
    return real(f)->pMethods->xCheckReservedLock(real(f), o);
  }
  static int file_control(sqlite3_file* f, int op, void* a) {
    return real(f)->pMethods->xFileControl(real(f), op, a);
  }
  static int sector_size(sqlite3_file* f) { return real(f)->pMethods->xSectorSize(real(f)); }
  static int device(sqlite3_file* f) {
    return real(f)->pMethods->xDeviceCharacteristics(real(f));
  }
  static int shm_map(sqlite3_file* f, int pg, int sz, int ext, void volatile** p) {
    return real(f)->pMethods->xShmMap(real(f), pg, sz, ext, p);
  }
  static int shm_lock(sqlite3_file* f, int off, int n, int fl) {
    return real(f)->pMethods->xShmLock(real(f), off, n, fl);
  }
  static void shm_barrier(sqlite3_file* f) { real(f)->pMethods->xShmBarrier(real(f)); }
  static int shm_unmap(sqlite3_file* f, int del) {
    return real(f)->pMethods->xShmUnmap(real(f), del);
  }
  static int fetch(sqlite3_file* f, sqlite3_int64 o, int n, void** p) {
    return real(f)->pMethods->xFetch(real(f), o, n, p);
  }
  static int unfetch(sqlite3_file* f, sqlite3_int64 o, void* p) {
    return real(f)->pMethods->xUnfetch(real(f), o, p);
  }

  static constexpr sqlite3_io_methods kMethods = {
      3,         &close,     &read,        &write,   &truncate,     &sync,
      &file_size, &lock,     &unlock,      &check_lock, &file_control, &sector_size,
      &device,    &shm_map,  &shm_lock,    &shm_barrier, &shm_unmap,  &fetch,
      &unfetch};

  sqlite3_vfs vfs_;
  sqlite3_vfs* base_ = nullptr;
  std::atomic<long> countdown_{-1};
  std::atomic<bool> persistent_{false};
  std::atomic<long> hits_{0};
};

}  // namespace ltd::testutil
