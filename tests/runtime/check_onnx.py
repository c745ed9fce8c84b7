"""Checks an ONNX file with the onnx package's checker (python3-onnx, Debian 12: ONNX 1.12), full
check including shape inference, then prints what the tests compare, one fact a line:
  ir_version N / opset DOMAIN VERSION / input NAME DIMS / output NAME DIMS /
  inferred NAME DIMS (the output after shape inference) / meta KEY VALUE / op TYPE COUNT
  (DIMS comma-separated). Strict shape inference rejects a declared output shape that the graph
  does not produce.

    /usr/bin/python3 tests/runtime/check_onnx.py MODEL.onnx   (Debian's python, which has onnx)

Exits 0 when the model passes, 1 when the checker rejects it, 2 when onnx is not installed.
"""
import collections
import sys

try:
    import onnx
    import onnx.checker
    import onnx.shape_inference
except ImportError as e:
    print(f"check_onnx: cannot import onnx ({e}); install Debian python3-onnx (scripts/setup.sh)",
          file=sys.stderr)
    sys.exit(2)


def dims(value_info):
    return ",".join(str(d.dim_value) if d.HasField("dim_value") else d.dim_param or "?"
                    for d in value_info.type.tensor_type.shape.dim)


def main():
    if len(sys.argv) != 2:
        print("usage: python3 check_onnx.py MODEL.onnx", file=sys.stderr)
        return 2
    try:
        model = onnx.load(sys.argv[1])
    except Exception as e:  # a missing file, or bytes that are not a ModelProto
        print(f"check_onnx: cannot load {sys.argv[1]}: {e}", file=sys.stderr)
        return 1
    try:
        onnx.checker.check_model(model, full_check=True)
        inferred = onnx.shape_inference.infer_shapes(model, check_type=True, strict_mode=True)
    except (onnx.checker.ValidationError, onnx.shape_inference.InferenceError) as e:
        print(f"check_onnx: {sys.argv[1]} rejected: {e}", file=sys.stderr)
        return 1
    print("ir_version", model.ir_version)
    for o in model.opset_import:
        print("opset", o.domain or "ai.onnx", o.version)
    for v in model.graph.input:
        print("input", v.name, dims(v))
    for v in model.graph.output:
        print("output", v.name, dims(v))
    for v in inferred.graph.output:
        print("inferred", v.name, dims(v))
    for p in model.metadata_props:
        print("meta", p.key, p.value)
    for op, n in sorted(collections.Counter(n.op_type for n in model.graph.node).items()):
        print("op", op, n)
    return 0


if __name__ == "__main__":
    sys.exit(main())
