// The round robin's submission, written from a result file alone (`shapestudy report RESULT
// --submission DIR`): what the TC105 organisers asked each group for.
//   DIR/spheres.csv   trial, seed, body, sphere, x, y, z (m): every reference sphere of every
//                     particle left at the end of every trial
//   DIR/answers.md    the questionnaire: software and version, parallel environment, contact
//                     model and every parameter, particle shape and size, how the initial
//                     configuration was made, wall speed, number of trials, and the results;
//                     every answer taken from the resolved case and the run record stored in the
//                     result
#pragma once

#include <string>

namespace ss::io {

/// Writes the submission of `result` into folder `dir` (created); returns the files written, one
/// per line. Throws RuntimeError for a file that is not a complete result.
std::string write_submission(const std::string& result, const std::string& dir);

}  // namespace ss::io
