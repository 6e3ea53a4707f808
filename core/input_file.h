#pragma once
// Opening an input file with an error that says what is wrong with it. On Linux an
// ifstream opens a folder without complaint and only its first read fails, which
// surfaced as "read error after line 0" or an empty config; every reader opens here.

#include <filesystem>
#include <fstream>

namespace perch::core {

// Throws InputError "PATH: is a folder, not a file" or "cannot open PATH: reason".
std::ifstream OpenInputFile(const std::filesystem::path& path,
                            std::ios::openmode mode = std::ios::in);

}  // namespace perch::core
