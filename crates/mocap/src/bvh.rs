//! BVH reader on bvh_anim, guarded against its panics. (Being written.)
