// Per-frame records: what makes a frame's outputs "complete" for resuming and for farm shards
// (issue 13 item 4, issue 14). After all of a frame's files are in place, record_<frame>.json
// is written atomically beside them; it holds the key of the settings that produced them and
// each file's size and content hash. A frame counts as complete only when its record matches
// the current key and every file still has the recorded size and hash: file presence alone is
// never trusted. Records and frame files are named through core/files.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace pixtrace {

/// A 64-bit FNV-1a hash of bytes, as 16 hex digits (identity, not security).
std::string contentHash(const std::string& bytes);
/// contentHash of a file's bytes; throws Error naming the file if it cannot be read.
std::string fileContentHash(const std::string& path);

/// Path of frame f's record in dir: record_<frame>.json.
std::string frameRecordPath(const std::string& dir, int frame);

/// True when frame f's record in dir was written for `key` and each recorded file exists with
/// the recorded size and hash. A missing, unreadable or stale record means "not complete".
bool frameIsComplete(const std::string& dir, int frame, const std::string& key);

/// Writes frame f's record for `key` over `fileNames` (names inside dir, all already written).
/// `manifestHash` names the sequence the frame belongs to (see forgetFramesOfOtherSequences);
/// `details` (any JSON, e.g. the filter's counters) is kept for recordedDetails.
void writeFrameRecord(const std::string& dir, int frame, const std::string& key, const std::string& manifestHash,
                      const std::vector<std::string>& fileNames, const nlohmann::json& details);

/// The `details` frame f's record holds (null when there is no readable record), so a log of
/// a resumed run can list skipped frames as the run that made them saw them.
nlohmann::json recordedDetails(const std::string& dir, int frame);

/// Removes frame f's record and then `fileNames`, before the frame is redone, so an interrupted
/// redo never leaves an old file that a reader could take for the new one.
void forgetFrame(const std::string& dir, int frame, const std::vector<std::string>& fileNames);

/// Removes the records in dir written under another manifest than `manifestHash`, and the files
/// they list (the leftovers of a different sequence in the same directory). Returns how many.
/// Safe beside shards of the same sequence: their records carry the same manifest hash.
int forgetFramesOfOtherSequences(const std::string& dir, const std::string& manifestHash);

/// The identity of an input frame for a later stage's key: the hash of its record when it has
/// one (which covers its files), else the hash of the files themselves (sequences written by
/// hand or by older versions).
std::string inputFrameIdentity(const std::string& dir, int frame, const std::vector<std::string>& fileNames);

/// Removes the temporaries an interrupted write of `fileNames` left in dir (".<name>.tmp-*").
/// Only the owner of those files may call it: a farm shard removes its own frames' leftovers.
int removeOrphanedTemporaries(const std::string& dir, const std::vector<std::string>& fileNames);
/// Removes every temporary in dir (".*.tmp-*"): for a process that owns the whole directory.
int removeAllOrphanedTemporaries(const std::string& dir);

}  // namespace pixtrace
