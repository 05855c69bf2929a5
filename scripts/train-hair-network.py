#!/usr/bin/python3
"""Trains the project's hair segmentation network (issue 17; the paper's appendix A trains an
FCN-32s on 13,900 photos, we have 1,490 labelled ones) and exports it as ONNX for OpenCV's dnn.

  scripts/train-hair-network.py --data ../shared/data/hair_seg_train -o OUT

Data: Figaro-1k's training split (every 10th photo, sorted by name, held out for validation) and
the CelebAMask-HQ subset's training split; its validation split validates. With --rendered, also
the renderer's frames as stage B shows them to the network (hairrecon render-set train --crops
DIR: the square around the head, or the whole frame where the head fills it), every 5th scene
held out for validation. The 12 photos of ../shared/data/hair_masks are the
test set and are never read here.

The network: a U-Net with 4 levels of 16, 32, 64 and 128 channels (1.29 M parameters; --width,
--levels and --max-channels give others: the model card measures 5 levels capped at 128), RGB in
[0, 1] at 128 x 128 (the whole photo stretched to a square, as OpenCV's blobFromImage does at
inference), one sigmoid output, the hair probability. 128 pixels and batches of 8 because a
training step costs 0.042 s per image on two cores there, 0.097 s at 160 and 0.38 s at 192
(measured on the 2-core VM: the step is memory-bound), which keeps 30 epochs near 40 minutes.
Fully convolutional, so OpenCV may run it at another size.

Augmentation, per sample: scale (the photo shrunk to as little as 0.45 of the square, so that a
head filling a third of a video frame is seen), aspect, rotation, translation, mirror, hue,
saturation, brightness and contrast, blur and JPEG re-encoding. Every random draw comes from a
generator seeded by (seed, epoch), so a run resumed from its checkpoint trains as if it had not
stopped. Writes OUT/checkpoint.pt after every epoch, OUT/hair_unet.onnx from the epoch with the
best mean validation IoU, and OUT/training.json with the per-epoch numbers. With --init
MODEL.onnx the run is a fine-tune of a model this program exported (its folded batch norms kept
frozen); the model card's "Fine-tuned further" measures two.
"""

import argparse
import json
import math
import os
import sys
import time

import cv2
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

STORE_SIZE = 320  # Photos are kept in memory with their longer side at this many pixels.


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--data", required=True, help="hair_seg_train/ (figaro1k/train, celebamask_hq/{train,val})")
    p.add_argument("--rendered", help="rendered training crops (hairrecon render-set train --crops DIR): DIR/images, "
                   "DIR/masks, named SCENE-NNNNN.png; every 5th scene by name validates")
    p.add_argument("-o", "--output", required=True, help="folder for checkpoint.pt, hair_unet.onnx, training.json")
    p.add_argument("--epochs", type=int, default=60)
    p.add_argument("--size", type=int, default=128, help="training input, pixels (square)")
    p.add_argument("--batch", type=int, default=8)
    p.add_argument("--learning-rate", type=float, default=2e-3, help="peak of the one-cycle schedule")
    p.add_argument("--width", type=int, default=16, help="channels of the first level (doubling per level)")
    p.add_argument("--levels", type=int, default=4, help="poolings of the U-Net (the input's side a multiple of 2^levels)")
    p.add_argument("--max-channels", type=int, default=0, help="the most channels of a level (0: no cap)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    p.add_argument("--limit", type=int, default=0, help="use only the first N photos of each split (a smoke test)")
    p.add_argument("--fresh", action="store_true", help="ignore an existing checkpoint instead of resuming")
    p.add_argument("--init", help="start from this exported hair_unet.onnx (same --width, --levels and --max-channels; needs python3-onnx): a "
                   "fine-tune. Its batch norms were folded into the convolutions at export, so they stay frozen")
    a = p.parse_args()
    for name in ("epochs", "size", "batch", "width", "threads"):
        if getattr(a, name) < 1:
            sys.exit(f"train-hair-network: --{name} must be at least 1")
    if not a.learning_rate > 0:
        sys.exit("train-hair-network: --learning-rate must be above 0")
    if a.init and not os.path.isfile(a.init):
        sys.exit(f"train-hair-network: --init {a.init}: no such file (expected a hair_unet.onnx this program exported)")
    if not 1 <= a.levels <= 6:
        sys.exit("train-hair-network: --levels must be 1 to 6")
    if a.max_channels < 0:
        sys.exit("train-hair-network: --max-channels must not be negative")
    if a.size % 2 ** a.levels:
        sys.exit(f"train-hair-network: --size must be a multiple of {2 ** a.levels} ({a.levels} halvings)")
    return a


# ---------------------------------------------------------------------------------------------
# Data


def read_pair(image_path, mask_path):
    image = cv2.imread(image_path, cv2.IMREAD_COLOR)
    if image is None:
        sys.exit(f"train-hair-network: {image_path}: not an image OpenCV can read")
    mask = cv2.imread(mask_path, cv2.IMREAD_GRAYSCALE)
    if mask is None:
        sys.exit(f"train-hair-network: {mask_path}: not a mask OpenCV can read (expected a 0/255 PNG)")
    scale = STORE_SIZE / max(image.shape[:2])
    size = (max(1, round(image.shape[1] * scale)), max(1, round(image.shape[0] * scale)))
    image = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
    mask = cv2.resize(mask, size, interpolation=cv2.INTER_AREA)  # Masks of another size (CelebA's 512) fit too.
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB), mask


def list_split(data, split):
    """[(image, mask)] of one split, sorted by name."""
    if split.startswith("figaro"):
        folder = os.path.join(data, "figaro1k", "train")
        mask_of = lambda name: name.replace("-org.jpg", "-gt.png")
    else:
        folder = os.path.join(data, "celebamask_hq", "val" if split == "celeba-val" else "train")
        mask_of = lambda name: name.replace(".jpg", "_hair.png")
    images = os.path.join(folder, "images")
    if not os.path.isdir(images):
        sys.exit(f"train-hair-network: {images}: missing (expected the layout of ../shared/data/hair_seg_train)")
    names = sorted(n for n in os.listdir(images) if n.lower().endswith(".jpg"))
    if split == "figaro-train":
        names = [n for i, n in enumerate(names) if i % 10 != 0]
    elif split == "figaro-val":
        names = names[::10]
    pairs = [(os.path.join(images, n), os.path.join(folder, "masks", mask_of(n))) for n in names]
    for _, m in pairs:
        if not os.path.isfile(m):
            sys.exit(f"train-hair-network: {m}: missing (every photo needs its mask)")
    return pairs


def list_rendered(folder, split):
    """[(image, mask)] of the rendered crops: every 5th scene (sorted by name) for validation."""
    images = os.path.join(folder, "images")
    if not os.path.isdir(images):
        sys.exit(f"train-hair-network: {images}: missing (expected hairrecon render-set train --crops {folder})")
    names = sorted(n for n in os.listdir(images) if n.lower().endswith(".png"))
    scene_of = lambda name: name.rsplit("-", 1)[0]
    scenes = sorted({scene_of(n) for n in names})
    held_out = set(scenes[::5])
    names = [n for n in names if (scene_of(n) in held_out) == (split == "rendered-val")]
    pairs = [(os.path.join(images, n), os.path.join(folder, "masks", n)) for n in names]
    for _, m in pairs:
        if not os.path.isfile(m):
            sys.exit(f"train-hair-network: {m}: missing (every crop needs its mask)")
    return pairs


def load_split(data, split, limit):
    pairs = list_rendered(data, split) if split.startswith("rendered") else list_split(data, split)
    if limit:
        pairs = pairs[:limit]
    return [read_pair(i, m) for i, m in pairs]


def augment(image, mask, size, rng):
    """A random view of one photo at size x size: the photo stretched to the square, then scaled,
    stretched, rotated and moved, mirrored, its colours and sharpness changed."""
    h, w = mask.shape
    zoom = rng.uniform(0.45, 1.25)
    aspect = math.exp(rng.uniform(-0.25, 0.25))
    angle = math.radians(rng.uniform(-20, 20))
    sx, sy = size / w * zoom * aspect, size / h * zoom / aspect
    c, s = math.cos(angle), math.sin(angle)
    a = np.array([[c * sx, -s * sy], [s * sx, c * sy]])
    centre_out = np.array([size / 2, size / 2]) + rng.uniform(-0.2, 0.2, 2) * size
    t = centre_out - a @ np.array([w / 2, h / 2])
    m = np.hstack([a, t[:, None]])
    border = cv2.BORDER_REFLECT_101 if rng.random() < 0.5 else cv2.BORDER_CONSTANT
    fill = tuple(int(v) for v in rng.integers(0, 256, 3))
    im = cv2.warpAffine(image, m, (size, size), flags=cv2.INTER_LINEAR, borderMode=border, borderValue=fill)
    mk = cv2.warpAffine(mask, m, (size, size), flags=cv2.INTER_LINEAR, borderMode=border, borderValue=0)
    if rng.random() < 0.5:
        im, mk = im[:, ::-1], mk[:, ::-1]
    hsv = cv2.cvtColor(np.ascontiguousarray(im), cv2.COLOR_RGB2HSV).astype(np.float32)
    hsv[..., 0] = (hsv[..., 0] + rng.uniform(-8, 8)) % 180
    hsv[..., 1] *= rng.uniform(0.6, 1.4)
    hsv[..., 2] *= rng.uniform(0.6, 1.4)
    im = cv2.cvtColor(np.clip(hsv, 0, 255).astype(np.uint8), cv2.COLOR_HSV2RGB).astype(np.float32)
    im = (im - 128) * rng.uniform(0.7, 1.3) + 128 + rng.uniform(-20, 20)
    im = np.clip(im, 0, 255).astype(np.uint8)
    if rng.random() < 0.3:
        im = cv2.GaussianBlur(im, (0, 0), rng.uniform(0.5, 1.5))
    if rng.random() < 0.3:
        ok, jpeg = cv2.imencode(".jpg", im, [cv2.IMWRITE_JPEG_QUALITY, int(rng.integers(30, 90))])
        im = cv2.imdecode(jpeg, cv2.IMREAD_UNCHANGED)
    return im, mk


def whole(image, mask, size):
    """The photo as inference sees it: stretched to size x size."""
    return (cv2.resize(image, (size, size), interpolation=cv2.INTER_AREA),
            cv2.resize(mask, (size, size), interpolation=cv2.INTER_AREA))


def to_tensors(pairs):
    images = torch.from_numpy(np.stack([p[0] for p in pairs])).permute(0, 3, 1, 2).float() / 255
    masks = torch.from_numpy(np.stack([p[1] for p in pairs])).float().unsqueeze(1) / 255
    return images, masks


# ---------------------------------------------------------------------------------------------
# The network


def block(cin, cout):
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
        nn.Conv2d(cout, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class HairUNet(nn.Module):
    """RGB in [0, 1] -> hair probability. The input's normalisation is learnt (a batch norm on
    the three channels), so the exported model needs no mean or scale from its user. `levels`
    poolings (the input's side a multiple of 2^levels), channels doubling from `width` per level up
    to `max_channels` (0: no cap)."""

    def __init__(self, width=16, levels=4, max_channels=0):
        super().__init__()
        c = [width * 2 ** k if not max_channels else min(width * 2 ** k, max_channels) for k in range(levels)]
        self.normalise = nn.BatchNorm2d(3)
        self.down = nn.ModuleList([block(cin, cout) for cin, cout in zip([3] + c[:-1], c)])
        self.bottom = block(c[-1], c[-1])
        ups, merges, below = [], [], c[-1]
        for channels in reversed(c):
            ups.append(nn.ConvTranspose2d(below, channels, 2, stride=2))
            merges.append(block(2 * channels, channels))
            below = channels
        self.up = nn.ModuleList(ups)
        self.merge = nn.ModuleList(merges)
        self.head = nn.Conv2d(c[0], 1, 1)

    def logits(self, x):
        x = self.normalise(x)
        skips = []
        for d in self.down:
            x = d(x)
            skips.append(x)
            x = F.max_pool2d(x, 2)
        x = self.bottom(x)
        for up, merge, skip in zip(self.up, self.merge, reversed(skips)):
            x = merge(torch.cat([up(x), skip], 1))
        return self.head(x)

    def forward(self, x):
        return torch.sigmoid(self.logits(x))

    def convolutions(self):
        """(convolution, its batch norm or None) in the order of the exported graph's nodes."""
        pairs = []
        for b in list(self.down) + [self.bottom]:
            pairs += [(b[0], b[1]), (b[3], b[4])]
        for up, merge in zip(self.up, self.merge):
            pairs += [(up, None), (merge[0], merge[1]), (merge[3], merge[4])]
        return pairs + [(self.head, None)]


def load_exported(model, path):
    """Loads the weights of an ONNX file that export() wrote from a HairUNet of the same width.
    The export folded each block's batch norm into its convolution (weight and bias), so the
    batch norms become the identity with the folded bias as their shift; the input's batch norm
    stays a node of its own. Returns the batch norms, which the fine-tune keeps frozen (batch
    statistics would undo the folding)."""
    try:
        import onnx
        import onnx.numpy_helper
    except ImportError:
        sys.exit("train-hair-network: --init needs python3-onnx (scripts/install-deps.sh --training)")
    try:
        graph = onnx.load(path).graph
    except Exception as e:  # onnx raises DecodeError, OSError and others for a bad file
        sys.exit(f"train-hair-network: {path}: not an ONNX model ({e})")
    if not graph.node:
        sys.exit(f"train-hair-network: {path}: not an ONNX model (no nodes)")
    weights = {i.name: torch.from_numpy(onnx.numpy_helper.to_array(i).copy()) for i in graph.initializer}
    convs = [n for n in graph.node if n.op_type in ("Conv", "ConvTranspose")]
    norms = [n for n in graph.node if n.op_type == "BatchNormalization"]
    pairs = model.convolutions()
    if len(convs) != len(pairs) or len(norms) != 1:
        sys.exit(f"train-hair-network: {path}: expected {len(pairs)} convolutions and 1 batch norm "
                 f"(a HairUNet exported by this program), found {len(convs)} and {len(norms)}")
    frozen = [model.normalise]
    with torch.no_grad():
        for k, (node, (conv, norm)) in enumerate(zip(convs, pairs)):
            w = weights.get(node.input[1])
            b = weights.get(node.input[2]) if len(node.input) > 2 else None
            if w is None or b is None or tuple(w.shape) != tuple(conv.weight.shape):
                sys.exit(f"train-hair-network: {path}: convolution {k + 1} ({node.name}) has no weights of shape "
                         f"{tuple(conv.weight.shape)} (another --width?)")
            conv.weight.copy_(w)
            if norm is None:
                conv.bias.copy_(b)
                continue
            norm.weight.fill_(1.0)
            norm.bias.copy_(b)
            norm.running_mean.zero_()
            norm.running_var.fill_(1.0 - norm.eps)
            frozen.append(norm)
        scale, shift, mean, var = (weights[name] for name in norms[0].input[1:5])
        model.normalise.weight.copy_(scale)
        model.normalise.bias.copy_(shift)
        model.normalise.running_mean.copy_(mean)
        model.normalise.running_var.copy_(var)
    return frozen


def set_training(model, frozen):
    model.train()
    for norm in frozen:
        norm.eval()


def loss_of(logits, target):
    bce = F.binary_cross_entropy_with_logits(logits, target)
    p = torch.sigmoid(logits)
    dice = 1 - (2 * (p * target).sum((1, 2, 3)) + 1) / (p.sum((1, 2, 3)) + target.sum((1, 2, 3)) + 1)
    return bce + dice.mean()


def evaluate(model, images, masks, batch, frozen):
    """IoU over the split's pixels (the probability at 0.5 against the mask at 0.5) and the mean
    per-photo IoU, at the network's input size."""
    model.eval()
    inter = union = 0.0
    per_photo = []
    with torch.no_grad():
        for i in range(0, len(images), batch):
            p = model(images[i:i + batch]) > 0.5
            t = masks[i:i + batch] > 0.5
            a = (p & t).sum((1, 2, 3)).double()
            b = (p | t).sum((1, 2, 3)).double()
            inter += a.sum().item()
            union += b.sum().item()
            per_photo += [1.0 if u == 0 else x / u for x, u in zip(a.tolist(), b.tolist())]
    set_training(model, frozen)
    return inter / max(union, 1), float(np.mean(per_photo)) if per_photo else 0.0


def progress(epoch, epochs, done, total, started, loss):
    elapsed = time.time() - started
    eta = elapsed / max(done, 1) * (total - done)
    bar = "#" * int(30 * done / total)
    sys.stderr.write(f"\repoch {epoch + 1}/{epochs} [{bar:<30}] {done}/{total} loss {loss:.4f} "
                     f"{elapsed:.0f} s, {eta:.0f} s left ")
    sys.stderr.flush()


def export(model, path, size, frozen):
    model.eval()
    tmp = path + ".tmp"
    torch.onnx.export(model, torch.zeros(1, 3, size, size), tmp, input_names=["rgb"], output_names=["hair"],
                      opset_version=11, do_constant_folding=True)
    os.replace(tmp, path)
    set_training(model, frozen)


def main():
    args = parse_args()
    torch.set_num_threads(args.threads)
    cv2.setNumThreads(1)
    torch.manual_seed(args.seed)
    os.makedirs(args.output, exist_ok=True)

    t0 = time.time()
    train = load_split(args.data, "figaro-train", args.limit) + load_split(args.data, "celeba-train", args.limit)
    val_splits = [(args.data, "figaro-val"), (args.data, "celeba-val")]
    if args.rendered:
        train += load_split(args.rendered, "rendered-train", args.limit)
        val_splits.append((args.rendered, "rendered-val"))
    val = {s: to_tensors([whole(i, m, args.size) for i, m in load_split(d, s, args.limit)]) for d, s in val_splits}
    print(f"data: {len(train)} training photos, validation {', '.join(f'{k} {len(v[0])}' for k, v in val.items())}; "
          f"read in {time.time() - t0:.0f} s", flush=True)

    model = HairUNet(args.width, args.levels, args.max_channels)
    frozen = load_exported(model, args.init) if args.init else []
    set_training(model, frozen)
    parameters = sum(p.numel() for p in model.parameters())
    optimiser = torch.optim.AdamW(model.parameters(), lr=args.learning_rate, weight_decay=1e-4)
    steps_per_epoch = math.ceil(len(train) / args.batch)
    schedule = torch.optim.lr_scheduler.OneCycleLR(optimiser, max_lr=args.learning_rate,
                                                   total_steps=args.epochs * steps_per_epoch, pct_start=0.15)
    history, best, start_epoch = [], -1.0, 0
    checkpoint = os.path.join(args.output, "checkpoint.pt")
    if os.path.isfile(checkpoint) and not args.fresh:
        state = torch.load(checkpoint)
        if state["args"] != {k: v for k, v in vars(args).items() if k not in ("fresh", "threads", "output")}:
            sys.exit(f"train-hair-network: {checkpoint} was made with other options; use --fresh or another -o")
        model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        schedule.load_state_dict(state["schedule"])
        history, best, start_epoch = state["history"], state["best"], state["epoch"] + 1
        print(f"resuming after epoch {start_epoch} of {args.epochs} from {checkpoint}", flush=True)
    print(f"network: U-Net, {parameters} parameters, input {args.size} x {args.size}; {args.threads} threads",
          flush=True)

    for epoch in range(start_epoch, args.epochs):
        rng = np.random.default_rng([args.seed, epoch])
        torch.manual_seed(args.seed * 1000003 + epoch)
        order = rng.permutation(len(train))
        started, total_loss = time.time(), 0.0
        for step in range(steps_per_epoch):
            batch = [augment(*train[k], args.size, rng) for k in order[step * args.batch:(step + 1) * args.batch]]
            images, masks = to_tensors(batch)
            loss = loss_of(model.logits(images), masks)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            schedule.step()
            total_loss += loss.item()
            progress(epoch, args.epochs, min((step + 1) * args.batch, len(train)), len(train), started,
                     total_loss / (step + 1))
        sys.stderr.write("\n")
        scores = {s: evaluate(model, *v, args.batch, frozen) for s, v in val.items()}
        mean_iou = float(np.mean([s[0] for s in scores.values()]))
        row = {"epoch": epoch + 1, "loss": total_loss / steps_per_epoch, "seconds": time.time() - started,
               "learning_rate": schedule.get_last_lr()[0], "mean_iou": mean_iou,
               **{f"{s}_iou": v[0] for s, v in scores.items()}, **{f"{s}_photo_iou": v[1] for s, v in scores.items()}}
        history.append(row)
        line = ", ".join(f"{s} IoU {v[0]:.4f}" for s, v in scores.items())
        print(f"epoch {epoch + 1}: loss {row['loss']:.4f}, {line}, {row['seconds']:.0f} s", flush=True)
        if mean_iou > best:
            best = mean_iou
            export(model, os.path.join(args.output, "hair_unet.onnx"), args.size, frozen)
            torch.save(model.state_dict(), os.path.join(args.output, "best.pt"))
        tmp = checkpoint + ".tmp"
        torch.save({"model": model.state_dict(), "optimiser": optimiser.state_dict(), "schedule": schedule.state_dict(),
                    "history": history, "best": best, "epoch": epoch,
                    "args": {k: v for k, v in vars(args).items() if k not in ("fresh", "threads", "output")}}, tmp)
        os.replace(tmp, checkpoint)

    summary = {"parameters": parameters, "input": args.size, "best_mean_iou": best,
               "best_epoch": max(history, key=lambda r: r["mean_iou"])["epoch"] if history else 0,
               "options": {k: v for k, v in vars(args).items() if k not in ("fresh", "output")},
               "torch": torch.__version__, "epochs": history}
    tmp = os.path.join(args.output, "training.json.tmp")
    with open(tmp, "w") as f:
        json.dump(summary, f, indent=1)
    os.replace(tmp, os.path.join(args.output, "training.json"))
    print(f"best mean validation IoU {best:.4f} at epoch {summary['best_epoch']}; "
          f"{os.path.join(args.output, 'hair_unet.onnx')}", flush=True)


if __name__ == "__main__":
    main()
