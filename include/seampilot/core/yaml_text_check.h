// The text check every YAML loader runs before OpenCV's parser sees a file.
#pragma once

#include <string>
#include <string_view>

namespace seampilot {

// Why OpenCV's YAML parser must not see `text`, or "" when the text may be parsed: control
// bytes, text that is not UTF-8, '---' / '...' with text after them on the line, a second
// document, text after '...', a '%' directive inside the document, a line indented less than
// the first key. OpenCV 4.6's parser hangs on such input (fuzz findings); a valid SeamPilot
// file never holds it. The message names the line.
std::string yamlTextProblem(std::string_view text);

}  // namespace seampilot
