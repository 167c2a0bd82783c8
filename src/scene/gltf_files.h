// How a glTF file, and every file it names, reaches tinygltf — checked before tinygltf sees it,
// because tinygltf trusts its input:
//  - the file is read once through core/input_file (a regular file, beneath the sandbox, within
//    the memory budget) and parsed from memory;
//  - a .glb's header and chunk lengths are checked in 64-bit arithmetic against the file's size
//    (tinygltf 2.7 lets the BIN chunk run 8 bytes past the end of the file);
//  - the JSON's nesting is bounded (core/json_nesting: tinygltf converts it recursively);
//  - tinygltf's own file access is replaced: the .bin buffers and images it names are opened the
//    same way (no CWD fallback, no lookup by name after the check), charged to the budget and
//    recorded as inputs. A missing image stays a warning (the material is left untextured); a
//    special file, a sandbox escape or a file over the budget is an error.
#pragma once
#include <tiny_gltf.h>

#include <string>
#include <vector>

#include "core/load_context.h"

namespace glint {

struct GltfSource {
  std::vector<unsigned char> bytes;  // the whole file
  bool binary = false;               // a .glb (by its magic number, not its extension)
  std::string baseDir;               // absolute folder the file's URIs are relative to
  // What tinygltf will hold while it parses and keeps the model: its JSON document and one
  // struct per element of every array (a 9 MB file of 3 M empty nodes took 3.3 GB: a node is 456
  // bytes, a material 2 144). Counted from the JSON before tinygltf sees it; charged while the
  // model is loaded.
  uint64_t modelBytes = 0;
};

// At most this many elements in any of a glTF's arrays (nodes, meshes, accessors, primitives of a
// mesh, …): tinygltf copies its structs as their vectors grow, so 3 M nodes take 30 s to parse.
constexpr uint64_t kMaxGltfArrayElements = uint64_t(1) << 20;

// Reads and checks `path` as described above. Throws InputError at `where`.
GltfSource readGltfSource(const std::string& path, const LoadContext& context, const SourceLocation& where);

// tinygltf's FsCallbacks, with this as their user data.
struct GltfFileAccess {
  const LoadContext& context;
  SourceLocation where;
  std::vector<std::string> refusals;  // failures that make the load an error, in order
  uint64_t bytesRead = 0;             // buffers and images read (charged while the model loads)
  tinygltf::FsCallbacks callbacks();
};

// After tinygltf has parsed: every failure the file access refused, every URI that is absolute
// or has a scheme or climbs out with ".." under --sandbox, and every extension in
// extensionsRequired that Glint does not implement, is an InputError naming the glTF path.
void checkGltfReferences(const tinygltf::Model& model, const GltfFileAccess& access, const std::string& path, bool sandboxed);

// Extensions Glint reads (and may therefore accept as required).
const std::vector<std::string>& supportedGltfExtensions();

}  // namespace glint
