#include "nn/net/teachnet_branch.h"

#include "nn/layers/tensor_ops.h"

namespace transteleop {

namespace {
// Output size of the stem and of each stage for an input of size s.
int pooled_size(int s) { return ((s + 2 * 3 - 7) / 2 + 1 - 3) / 2 + 1; }
int stage_out(int s) { return (s - 1) / 2 + 1; }

// CBR: the conv of o (without its bias), BN, ReLU.
ConvBlockOptions cbr(ConvBlockOptions o) {
  o.bias = false;
  o.batch_norm = true;
  o.act = Activation::kReLU;
  return o;
}
}  // namespace

template <typename T>
TeachNetBranchT<T>::Stage::Stage(int cin, int c)
    : x1(cbr({.in = cin, .out = c, .kernel = 3, .pad = 1})),
      x2a(cbr({.in = c, .out = c, .kernel = 3, .pad = 1})),
      x2b(cbr({.in = c, .out = c, .kernel = 3, .pad = 1})),
      down(cbr({.in = c, .out = c, .kernel = 1, .stride = 2})) {}

template <typename T>
TeachNetBranchT<T>::TeachNetBranchT(const TeachNetConfig& c)
    : config_(c),
      head_(c.fc_widths.empty() ? 1 : c.fc_widths.back(), c.joints, true) {
  TT_CHECK(!c.stage_channels.empty() && !c.fc_widths.empty(), "TeachNet needs stages and FC layers");
  int s = pooled_size(c.image_size);
  TT_CHECK(s > 0, "TeachNet input ", c.image_size, " too small");
  stem_ = std::make_unique<ConvBlockT<T>>(
      cbr({.in = 1, .out = c.stem_channels, .kernel = 7, .stride = 2, .pad = 3}));
  int ch = c.stem_channels;
  for (int w : c.stage_channels) {
    stages_.push_back(std::make_unique<Stage>(ch, w));
    ch = w;
    s = stage_out(s);
  }
  flat_ = ch * s * s;
  int in = flat_;
  for (int w : c.fc_widths) {
    fc_.push_back(std::make_unique<LinearBlockT<T>>(
        LinearBlockOptions{.in = in, .out = w, .batch_norm = true, .act = Activation::kReLU}));
    in = w;
  }
}

template <typename T>
typename TeachNetBranchT<T>::Outputs TeachNetBranchT<T>::forward(ExecContext& ctx,
                                                                 const TensorT<T>& image) {
  TT_CHECK(image.rank() == 4 && image.dim(1) == 1 && image.dim(2) == config_.image_size &&
               image.dim(3) == config_.image_size,
           "TeachNet input ", image.shape(), " expected (N, 1, ", config_.image_size, ", ",
           config_.image_size, ")");
  pool_.forward(ctx, stem_->forward(ctx, image), &pooled_, &pool_cache_);
  const TensorT<T>* x = &pooled_;
  for (auto& st : stages_) {
    const TensorT<T>& x1 = st->x1.forward(ctx, *x);
    const TensorT<T>& x2 = st->x2b.forward(ctx, st->x2a.forward(ctx, x1));
    add_forward(ctx, x1, x2, &st->sum);
    x = &st->down.forward(ctx, st->sum);
  }
  map_shape_ = x->shape();
  flatten_forward(*x, &flat_in_);
  x = &flat_in_;
  for (auto& f : fc_) x = &f->forward(ctx, *x);
  head_.forward(ctx, *x, &joints_, &head_cache_);
  return {x, &joints_};
}

template <typename T>
void TeachNetBranchT<T>::backward(ExecContext& ctx, const TensorT<T>& d_embedding,
                                  const TensorT<T>& d_joints) {
  // The embedding feeds the head and (through the losses) d_embedding: both gradients add.
  const TensorT<T>& emb = fc_.back()->output();
  g_emb_.resize_zero(emb.shape());
  if (d_joints.size()) head_.backward(ctx, d_joints, head_cache_, &g_emb_);
  if (d_embedding.size()) accumulate(ctx, d_embedding, &g_emb_);
  TensorT<T>* g = &g_emb_;
  for (int i = int(fc_.size()) - 1; i >= 0; --i) {
    fc_[i]->backward(ctx, *g, &g_a_);
    std::swap(g_a_, g_b_);
    g = &g_b_;
  }
  reshape_forward(*g, map_shape_, &g_a_);
  TensorT<T>* gm = &g_a_;
  for (int i = int(stages_.size()) - 1; i >= 0; --i) {
    Stage& st = *stages_[i];
    // y = down(x1 + x2), x2 = x2b(x2a(x1)), x1 = x1(x): d(x1) = d(sum) + x2's path back to x1.
    st.down.backward(ctx, *gm, &st.g_sum);
    st.x2b.backward(ctx, st.g_sum, &st.g_x1);
    st.x2a.backward(ctx, st.g_x1, &st.g_in);
    accumulate(ctx, st.g_sum, &st.g_in);
    st.x1.backward(ctx, st.g_in, &st.g_x1);
    gm = &st.g_x1;
  }
  pool_.backward(ctx, *gm, pool_cache_, &g_b_);
  stem_->backward(ctx, g_b_, nullptr);
}

// Each block's list (get(block)) under its name, in the order of the network.
template <typename T>
template <typename Get>
std::vector<ParamRefT<T>> TeachNetBranchT<T>::collect(Get get) {
  std::vector<ParamRefT<T>> p;
  append_params("stem.", get(*stem_), &p);
  for (size_t i = 0; i < stages_.size(); ++i) {
    const std::string s = "stage" + std::to_string(i) + ".";
    append_params(s + "x1.", get(stages_[i]->x1), &p);
    append_params(s + "x2a.", get(stages_[i]->x2a), &p);
    append_params(s + "x2b.", get(stages_[i]->x2b), &p);
    append_params(s + "down.", get(stages_[i]->down), &p);
  }
  for (size_t i = 0; i < fc_.size(); ++i)
    append_params("fc" + std::to_string(i) + ".", get(*fc_[i]), &p);
  return p;
}

template <typename T>
std::vector<ParamRefT<T>> TeachNetBranchT<T>::params() {
  std::vector<ParamRefT<T>> p = collect([](auto& block) { return block.params(); });
  append_params("head.", head_.params(), &p);
  return p;
}

template <typename T>
std::vector<ParamRefT<T>> TeachNetBranchT<T>::buffers() {
  return collect([](auto& block) { return block.buffers(); });
}

template class TeachNetBranchT<float>;
template class TeachNetBranchT<double>;

}  // namespace transteleop
