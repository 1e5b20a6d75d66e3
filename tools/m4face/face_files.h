// The files a face is read from, so that no output of a command replaces one.
#pragma once

#include <string>
#include <vector>

namespace m4face::cli {

// `face` itself (the default head's face file when empty) and, for a description (.json),
// every part's mesh and texture; for every OBJ mesh among them, its material libraries and
// the images they name (face::obj_named_files), for every glTF mesh its external buffers
// and images (face::gltf_named_files): inputs for resolve_output (cli_output.h)
// besides the command's own. A description that cannot be read or parsed gives only itself
// (loading it says why).
std::vector<std::string> face_files(const std::string& face);

// "<option> <output> is the input <file>; refusing ..." when `output` is one of `files`
// (the same file, also through links), else empty: for outputs not named by -o.
std::string output_is_input(const std::string& option, const std::string& output,
                            const std::vector<std::string>& files);

}  // namespace m4face::cli
