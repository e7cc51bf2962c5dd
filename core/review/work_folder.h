#pragma once
// Where the studio keeps what it derives from a pair of epochs: review sessions, k-means cluster
// ids, training runs. Beside epoch 2 when that folder is writable (the analyst finds them with the
// data, as a CloudCompare .bin sits beside its LAS); else, or whenever $DC3DCD_WORK_DIR is set, a
// per-user folder keyed by epoch 2's absolute path, so a campaign on a read-only share is reviewed
// (and resumed) all the same.
#include <string>
#include <vector>

namespace dc3dcd {

// The folder for `epoch2Path` (created when it is the per-user one).
std::string workFolderFor(const std::string& epoch2Path);

// The rule itself, for tests: beside epoch 2 when `besideWritable`, else
// <perUserRoot>/<epoch-2 stem>-<16 hex digits of a hash of its absolute path> (not created).
std::string workFolderFor(const std::string& epoch2Path, bool besideWritable, const std::string& perUserRoot);

// $DC3DCD_WORK_DIR, else $XDG_DATA_HOME/dc3dcd/work, else $HOME/.local/share/dc3dcd/work, else
// <temp>/dc3dcd-work.
std::string perUserWorkRoot();

// "<stem>-N" for the smallest N >= 1 such that no "<stem>-N<ext>" exists for any of `extensions`:
// outputs that must never overwrite earlier work (refined maps and their sessions, archived
// sessions of an earlier run).
std::string firstFreeNumbered(const std::string& stem, const std::vector<std::string>& extensions);

}  // namespace dc3dcd
