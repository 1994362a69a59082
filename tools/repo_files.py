"""The files of the source tree the repository checks read (tools/check_*.py)."""
import os

# Never scanned: VCS metadata, caches, and build trees (build/, build-*/, or any
# folder holding a CMakeCache.txt).
ALWAYS_SKIPPED = {".git", "node_modules", "__pycache__"}


def is_build_dir(path):
    name = os.path.basename(path)
    return (name == "build" or name.startswith("build-")
            or os.path.exists(os.path.join(path, "CMakeCache.txt")))


def tree_files(root, extensions, skip_dirs=()):
    """Repository-relative paths (forward slashes, sorted walk) of the files whose
    name ends with one of `extensions`, outside `skip_dirs` and build trees."""
    skipped = ALWAYS_SKIPPED | set(skip_dirs)
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames
                             if d not in skipped and not is_build_dir(os.path.join(dirpath, d)))
        for name in sorted(filenames):
            if name.endswith(tuple(extensions)):
                yield os.path.relpath(os.path.join(dirpath, name), root).replace(os.sep, "/")
