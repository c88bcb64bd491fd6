"""MediaPipe Pose over a video or a list of images, for `reconstruct detect`.

Usage: python3 detect.py REQUEST.json OUTPUT.json ERROR.txt
REQUEST: {"video": PATH} or {"images": [PATH, ...]}, "every": N (detect on every N-th frame), and
optionally "person": [X, Y], a pixel on the person to follow where they first appear.
OUTPUT: {"fps"?: FPS, "image_size": [W, H], "frames": [{"frame": N, "landmarks": [...]}]}, the
layout pointlight's MediaPipe reader takes; a frame without a person has "landmarks": [].
A frame where the whole picture shows nobody is searched again in parts of it (around the last
person found, then nine overlapping half-size parts), where a person too small for the detector's
input looks larger. With "person", each frame is searched around that person alone (their box in
the frame before, else around the pixel given), so that another person in the picture is never
taken for them. Without it, the first frame that shows anyone is searched for everyone (the
whole picture and the nine parts); when it shows several, the largest is followed that way.
Standard error carries "progress DONE TOTAL" lines (and MediaPipe's own logging). Before a
failing exit the reason is written to ERROR.txt, apart from that logging, which may interleave
with a line on standard error: 3 = mediapipe or OpenCV cannot be imported, 4 = an input cannot
be decoded, 5 = the model fails.
"""
import json
import sys

MISSING, UNREADABLE, MODEL = 3, 4, 5
# MediaPipe's landmarks of pointlight's 12 joints (pointlight-import's SOURCE_INDICES).
USED = (11, 12, 13, 14, 15, 16, 23, 24, 25, 26, 27, 28)


def fail(code, message):
    with open(sys.argv[3], "w") as f:
        f.write(message)
    sys.exit(code)


def main():
    request_path, output_path = sys.argv[1], sys.argv[2]
    with open(request_path) as f:
        request = json.load(f)
    try:
        import cv2
        import mediapipe as mp
    except Exception as e:  # any import failure means the detector is not installed
        fail(MISSING, f"cannot import the detector ({type(e).__name__}: {e})")
    every = int(request["every"])
    try:
        pose = mp.solutions.pose.Pose(static_image_mode=False, model_complexity=1, min_detection_confidence=0.5)
        # For frames where the whole picture shows nobody: the same model on a part of it, where
        # a person too small for the detector's input looks larger.
        close = mp.solutions.pose.Pose(static_image_mode=True, model_complexity=1, min_detection_confidence=0.5)
    except Exception as e:
        fail(MODEL, f"MediaPipe Pose's model does not load ({type(e).__name__}: {e})")

    def on_picture(found, part=None):
        """A result's landmarks in the whole picture's normalised coordinates ([] for nobody);
        `part` is (x0, y0, x1, y1, w, h) when it was found in that part of a w x h picture."""
        if found.pose_landmarks is None:
            return []
        if part is None:
            return [{"x": l.x, "y": l.y, "visibility": l.visibility} for l in found.pose_landmarks.landmark]
        x0, y0, x1, y1, w, h = part
        return [{"x": (x0 + l.x * (x1 - x0)) / w, "y": (y0 + l.y * (y1 - y0)) / h, "visibility": l.visibility}
                for l in found.pose_landmarks.landmark]

    def in_part(rgb, box):
        """MediaPipe on the part (x0, y0, x1, y1) of the picture, in whole-picture coordinates."""
        h, w = rgb.shape[:2]
        x0, y0, x1, y1 = (int(max(0, box[0])), int(max(0, box[1])), int(min(w, box[2])), int(min(h, box[3])))
        if x1 - x0 < 32 or y1 - y0 < 32:
            return []
        return on_picture(close.process(rgb[y0:y1, x0:x1]), (x0, y0, x1, y1, w, h))

    def sureness(landmarks):
        """The mean visibility of the 12 landmarks pointlight reads."""
        return sum(landmarks[i]["visibility"] for i in USED) / len(USED)

    def in_parts(rgb, last):
        """A person the whole picture missed: around the last one found, if it is sure there;
        else the surest of the nine overlapping half-size parts of the picture ([] for none)."""
        h, w = rgb.shape[:2]
        if last is not None:
            near = in_part(rgb, near_box(box(last, w, h, range(len(last)))))
            if near and sureness(near) >= 0.5:
                return near
        found = [in_part(rgb, part) for part in halves(w, h)]
        return max((f for f in found if f), key=sureness, default=[])

    def halves(w, h):
        """The nine overlapping half-size parts of a w x h picture, as boxes."""
        return [(fx * w, fy * h, (fx + 0.5) * w, (fy + 0.5) * h) for fy in (0.0, 0.25, 0.5) for fx in (0.0, 0.25, 0.5)]

    def everyone(rgb, first):
        """The people in the picture: `first` (found already) and each other person the nine
        half-size parts find; a finding is the same person as another when either's box holds
        the other's centre."""
        h, w = rgb.shape[:2]
        people = [first]
        for part in halves(w, h):
            found = in_part(rgb, part)
            if found and not any(same(box(found, w, h), box(p, w, h)) for p in people):
                people.append(found)
        return people

    def same(a, b):
        """Whether box `a` holds the centre of box `b`, or `b` the centre of `a`."""
        return holds(a, *centre(b), 0.0) or holds(b, *centre(a), 0.0)

    def centre(b):
        return (b[0] + b[2]) / 2, (b[1] + b[3]) / 2

    def extent(landmarks, w, h):
        """The diagonal of the 12 joints' box, pixels: how large a person looks."""
        b = box(landmarks, w, h)
        return ((b[2] - b[0]) ** 2 + (b[3] - b[1]) ** 2) ** 0.5

    def box(landmarks, w, h, joints=USED):
        """The pixel box (x0, y0, x1, y1) of the landmarks `joints` (pointlight's 12)."""
        xs, ys = [landmarks[i]["x"] * w for i in joints], [landmarks[i]["y"] * h for i in joints]
        return min(xs), min(ys), max(xs), max(ys)

    def around(b, half):
        """The square reaching `half` pixels each way from the centre of box `b`."""
        cx, cy = centre(b)
        return cx - half, cy - half, cx + half, cy + half

    def near_box(b):
        """The square where a person of box `b` is looked for in the next frame: three times
        their box's larger side (at least 32 px) across."""
        return around(b, 1.5 * max(b[2] - b[0], b[3] - b[1], 32))

    def holds(b, x, y, margin):
        """Whether box `b`, grown by `margin` of its size on each side, holds the pixel (x, y)."""
        mx, my = margin * (b[2] - b[0]), margin * (b[3] - b[1])
        return b[0] - mx <= x <= b[2] + mx and b[1] - my <= y <= b[3] + my

    def followed(rgb, followed_box):
        """The person followed: searched in a square around their last box (a square of the
        picture's height around the pixel given, until they are found), and taken only if their
        box holds the centre of the last one, or the pixel given ([] for nobody)."""
        h, w = rgb.shape[:2]
        if followed_box is None:
            x, y = request["person"]
            at = (x, y, x, y)
            region = around(at, h / 2)
        else:
            at = followed_box
            region = near_box(at)
        found = in_part(rgb, region)
        if found and holds(box(found, w, h), *centre(at), 0.1):
            return found
        return []

    fps = None
    if "video" in request:
        capture = cv2.VideoCapture(request["video"])
        if not capture.isOpened():
            fail(UNREADABLE, f"{request['video']}: not a video that OpenCV can decode")
        rate = capture.get(cv2.CAP_PROP_FPS)
        fps = rate if 0.1 <= rate <= 10000 else None

    def frames():
        """(frame number, file, image) in order; the image is None for frames skipped by --every."""
        if "video" in request:
            path = request["video"]
            total = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
            n = 0
            while True:
                ok = capture.grab()
                if not ok:
                    break
                image = None
                if n % every == 0:
                    ok, image = capture.retrieve()
                    if not ok:
                        fail(UNREADABLE, f"{path}: frame {n}: cannot be decoded")
                yield n, path, image, total
                n += 1
            if n == 0:
                fail(UNREADABLE, f"{path}: no frame can be decoded")
            if total > 0 and n < total:
                fail(UNREADABLE, f"{path}: frame {n}: decoding stops there, but the video has {total} frames (truncated?)")
        else:
            images = request["images"]
            for n, path in enumerate(images):
                image = None
                if n % every == 0:
                    image = cv2.imread(path, cv2.IMREAD_COLOR)
                    if image is None:
                        fail(UNREADABLE, f"{path}: frame {n}: not an image that OpenCV can decode")
                yield n, path, image, len(images)

    size = None
    last = None
    followed_box = None
    # Without "person": the tracker's person, unless the first frame with anyone shows several;
    # then the largest of them, followed as "person" follows.
    following = "person" in request
    out = []
    for n, path, image, total in frames():
        if image is None:
            continue
        h, w = image.shape[:2]
        if size is None:
            size = [w, h]
        elif size != [w, h]:
            fail(UNREADABLE, f"{path}: frame {n}: {w}x{h} pixels, but the first frame is {size[0]}x{size[1]}")
        if "person" in request and not out:
            x, y = request["person"]
            if not (x < w and y < h):
                fail(UNREADABLE, f"{path}: frame {n}: --person {x:g},{y:g} is outside the {w}x{h} picture")
        rgb = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
        try:
            if following:
                landmarks = followed(rgb, followed_box)
            else:
                landmarks = on_picture(pose.process(rgb)) or in_parts(rgb, last)
                if landmarks and last is None:
                    people = everyone(rgb, landmarks)
                    following = len(people) > 1
                    landmarks = max(people, key=lambda p: extent(p, w, h))
        except Exception as e:
            fail(MODEL, f"{path}: frame {n}: MediaPipe Pose fails ({type(e).__name__}: {e})")
        if landmarks:
            last = landmarks
            followed_box = box(landmarks, w, h)
        out.append({"frame": n, "landmarks": landmarks})
        print(f"progress {n + 1} {max(total, n + 1)}", file=sys.stderr, flush=True)
    with open(output_path, "w") as f:
        document = {"image_size": size, "frames": out}
        if fps is not None:
            document["fps"] = fps
        json.dump(document, f)


if __name__ == "__main__":
    main()
