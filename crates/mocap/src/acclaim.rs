//! ASF/AMC (Acclaim) skeleton and motion reader with forward kinematics. (Being written.)
