// What every loader of input files is handed: where files may come from (the sandbox), the memory
// budget that decoded data is charged to before it is allocated, and the record of every file
// read (no output may be written over one of them).
#pragma once
#include <vector>

#include "core/input_file.h"
#include "core/memory.h"

namespace glint {

struct LoadContext {
  const Sandbox* sandbox = nullptr;              // --sandbox; null: any path
  MemoryBudget* budget = nullptr;                // null: nothing is charged (tests that load one file)
  std::vector<FileIdentity>* filesRead = nullptr;  // null: not recorded

  // Opens an input (InputFile::open) and records it.
  InputFile open(const std::string& path, const SourceLocation& where) const {
    InputFile f = InputFile::open(path, sandbox, where);
    if (filesRead) filesRead->push_back(f.identity());
    return f;
  }
  void record(const FileIdentity& id) const {
    if (filesRead) filesRead->push_back(id);
  }
  void charge(uint64_t bytes, const std::string& what, const SourceLocation& where) const {
    if (budget) budget->charge(bytes, what, where);
  }
  void checkTransient(uint64_t bytes, const std::string& what, const SourceLocation& where) const {
    if (budget) budget->checkTransient(bytes, what, where);
  }
  // The most a whole-file read may take: what the budget has left.
  uint64_t readLimit() const { return budget ? budget->remaining() : UINT64_MAX; }
};

}  // namespace glint
