// Clang's thread-safety annotations (after LevelDB's port/thread_annotations.h):
// with clang and -Wthread-safety, an access to a GUARDED_BY member without
// its mutex, or a call to a REQUIRES function without it, is a compile error
// in the clang builds (tools/fuzz.sh, the ThreadSanitizer build of
// tools/sanitize.sh). Other compilers see nothing. Use them with
// slamdb::Mutex and slamdb::MutexLock (util/mutex.h): std::mutex carries no
// annotations in libstdc++.
#pragma once

#if defined(__clang__)
#define SLAMDB_THREAD_ANNOTATION(x) __attribute__((x))
#else
#define SLAMDB_THREAD_ANNOTATION(x)
#endif

#define CAPABILITY(x) SLAMDB_THREAD_ANNOTATION(capability(x))
#define SCOPED_CAPABILITY SLAMDB_THREAD_ANNOTATION(scoped_lockable)
#define GUARDED_BY(x) SLAMDB_THREAD_ANNOTATION(guarded_by(x))
#define PT_GUARDED_BY(x) SLAMDB_THREAD_ANNOTATION(pt_guarded_by(x))
#define ACQUIRED_BEFORE(...) SLAMDB_THREAD_ANNOTATION(acquired_before(__VA_ARGS__))
#define ACQUIRED_AFTER(...) SLAMDB_THREAD_ANNOTATION(acquired_after(__VA_ARGS__))
#define REQUIRES(...) SLAMDB_THREAD_ANNOTATION(requires_capability(__VA_ARGS__))
#define ACQUIRE(...) SLAMDB_THREAD_ANNOTATION(acquire_capability(__VA_ARGS__))
#define RELEASE(...) SLAMDB_THREAD_ANNOTATION(release_capability(__VA_ARGS__))
#define EXCLUDES(...) SLAMDB_THREAD_ANNOTATION(locks_excluded(__VA_ARGS__))
#define ASSERT_CAPABILITY(x) SLAMDB_THREAD_ANNOTATION(assert_capability(x))
#define RETURN_CAPABILITY(x) SLAMDB_THREAD_ANNOTATION(lock_returned(x))
#define NO_THREAD_SAFETY_ANALYSIS SLAMDB_THREAD_ANNOTATION(no_thread_safety_analysis)
