//! The navigation encoder: per-modality embeddings summed, then an LSTM along each crop.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig, Lstm, LstmConfig, LstmState};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};
use sacnav_shared::{LIDAR_RAYS, NUM_GOAL_CLASSES};

use crate::encoder::Encoder;
use crate::lstm_sequence::lstm_sequence;
use crate::mlp::{Mlp, MlpConfig};
use crate::nav_input::{NavInput, NavInputConfig};
use crate::patches::Patches;
use crate::resnet::{ResNet, ResNetConfig};
use crate::seeded_init::reseed;
use crate::tap_conv::{TapConv, TapConvConfig};

/// One convolution: output channels, kernel, stride (no padding).
pub type ConvSpec = (usize, usize, usize);

/// Sizes of a [`NavEncoder`].
#[derive(Debug, Clone, PartialEq)]
pub struct NavEncoderConfig {
    /// Which observations it reads, and their scaling.
    pub input: NavInputConfig,
    /// Image side in pixels before pooling (the frame layout's).
    pub image_side: usize,
    /// The image trunk.
    pub image: ImageTrunk,
    /// LiDAR 1-D convolutions (ReLU after each), then a linear layer to the embedding.
    pub lidar_convs: Vec<ConvSpec>,
    /// Width of every embedding, and of the MLPs of the previous action, the bump bit and
    /// the goal.
    pub embed: usize,
    /// LSTM hidden size: the features the heads see.
    pub lstm: usize,
}

impl NavEncoderConfig {
    /// The `small` preset for CPUs and tests: images pooled 4× (64 → 16 pixels) through two
    /// convolutions, LiDAR through three 1-D convolutions, embeddings of 128, LSTM of 128.
    ///
    /// The first image convolution and the first LiDAR convolution read their inputs
    /// unfolded into patches ([`Patches`]): one matrix product each.
    pub fn small(input: NavInputConfig, image_side: usize) -> Self {
        let image = vec![(16, 3, 2), (32, 3, 1)];
        let lidar_convs = vec![(8, 5, 3), (16, 3, 2), (16, 3, 2)];
        let first = |specs: &[ConvSpec]| {
            specs
                .first()
                .map(|&(_, kernel, stride)| Patches { kernel, stride })
        };
        let input = NavInputConfig {
            image_patches: first(&image),
            lidar_patches: first(&lidar_convs),
            ..input
        };
        Self {
            input,
            image_side,
            image: ImageTrunk::Convs(image),
            lidar_convs,
            embed: 128,
            lstm: 128,
        }
    }

    /// The `paper` preset for GPUs: images (not pooled unless `input` says so) through a
    /// ResNet-50 with channel counts divided by 4, LiDAR through three 1-D convolutions and a
    /// linear layer, embeddings of 128, LSTM of 512.
    pub fn paper(input: NavInputConfig, image_side: usize) -> Self {
        Self {
            input,
            image_side,
            image: ImageTrunk::ResNet50 { divisor: 4 },
            lidar_convs: vec![(32, 5, 2), (64, 3, 2), (64, 3, 2)],
            embed: 128,
            lstm: 512,
        }
    }

    /// The encoder, initialised on `device` from `seed` alone ([`reseed`]): the same seed
    /// gives the same weights whatever else draws from burn's generator.
    pub fn init_seeded(&self, device: &Device, seed: u64) -> NavEncoder {
        reseed(self.init(device), seed)
    }

    /// The encoder, initialised on `device` by burn's generator.
    pub fn init(&self, device: &Device) -> NavEncoder {
        let e = self.embed;
        let image = (self.input.channels() > 0).then(|| {
            let channels = self.input.channels();
            match &self.image {
                ImageTrunk::Convs(specs) => {
                    let side = self.image_side / self.input.image_scale.max(1);
                    let first = FirstLayer::new(
                        self.input.image_patches,
                        specs,
                        side,
                        channels,
                        |p| p.width_2d(channels),
                        device,
                    );
                    let (convs, side, channels) = first.tap_convs(2, device);
                    ImageNet::Convs(ConvNet {
                        patch: first.patch,
                        patch_side: first.len,
                        convs,
                        fc: LinearConfig::new(channels * side * side, e).init(device),
                    })
                }
                ImageTrunk::ResNet50 { divisor } => {
                    ImageNet::ResNet(ResNetConfig::resnet50(channels, *divisor, e).init(device))
                }
            }
        });
        let lidar = self.input.lidar.then(|| {
            let first = FirstLayer::new(
                self.input.lidar_patches,
                &self.lidar_convs,
                LIDAR_RAYS,
                3,
                |p| p.width_1d(3),
                device,
            );
            let (convs, len, channels) = first.tap_convs(1, device);
            LidarNet {
                patch: first.patch,
                patch_len: first.len,
                convs,
                fc: LinearConfig::new(channels * len, e).init(device),
            }
        });
        let small = |input: usize| MlpConfig::new(input, e).with_hidden(&[e]).init(device);
        NavEncoder {
            image,
            lidar,
            prev_action: small(2),
            bump: small(1),
            goal: small(NUM_GOAL_CLASSES as usize),
            lstm: LstmConfig::new(e, self.lstm, true).init(device),
            features: self.lstm,
        }
    }
}

/// The first convolution of a trunk made a linear layer on unfolded patches, when the input
/// is unfolded: the layer, the positions along a side and the channels after it, and the
/// convolutions still to build.
struct FirstLayer<'a> {
    patch: Option<Linear>,
    len: usize,
    channels: usize,
    rest: &'a [ConvSpec],
}

impl<'a> FirstLayer<'a> {
    /// For `specs` on inputs of `len` positions a side and `channels` channels; `width`
    /// gives the values of one patch.
    fn new(
        patches: Option<Patches>,
        specs: &'a [ConvSpec],
        len: usize,
        channels: usize,
        width: impl Fn(Patches) -> usize,
        device: &Device,
    ) -> Self {
        match (patches, specs.split_first()) {
            (Some(p), Some((&(out, k, s), rest))) => {
                assert_eq!(
                    (p.kernel, p.stride),
                    (k, s),
                    "the patches must be the first convolution's"
                );
                Self {
                    patch: Some(LinearConfig::new(width(p), out).init(device)),
                    len: p.out_len(len),
                    channels: out,
                    rest,
                }
            }
            _ => Self {
                patch: None,
                len,
                channels,
                rest: specs,
            },
        }
    }

    /// The convolutions after the first layer as [`TapConv`]s on `dims`-dimensional maps,
    /// with the positions along a side and the channels after the last.
    fn tap_convs(&self, dims: usize, device: &Device) -> (Vec<TapConv>, usize, usize) {
        let (mut side, mut channels) = (self.len, self.channels);
        let mut convs = Vec::with_capacity(self.rest.len());
        for &(out, kernel, stride) in self.rest {
            let conv = TapConvConfig {
                channels,
                out,
                patches: Patches { kernel, stride },
                side,
                dims,
            };
            convs.push(conv.init(device));
            side = conv.out_side();
            channels = out;
        }
        (convs, side, channels)
    }
}

/// The image trunk of a [`NavEncoderConfig`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ImageTrunk {
    /// Convolutions without padding (ReLU after each), then a linear layer to the embedding.
    Convs(Vec<ConvSpec>),
    /// ResNet-50 with its channel counts divided by `divisor` ([`ResNetConfig::resnet50`]).
    ResNet50 {
        /// Channel divisor (the paper's is 4).
        divisor: usize,
    },
}

/// The image embedder.
// burn's modules cannot be boxed; one embedder exists per encoder, so the size gap is moot.
#[allow(clippy::large_enum_variant)]
#[derive(Module, Debug)]
pub enum ImageNet {
    /// A few convolutions.
    Convs(ConvNet),
    /// A residual network.
    ResNet(ResNet),
}

impl ImageNet {
    /// `[N, C, H, W]` → `[N, embed]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        match self {
            Self::Convs(net) => net.forward(x),
            Self::ResNet(net) => net.forward(x),
        }
    }
}

/// Image convolutions and a linear layer, on channels-last maps: the first convolution may
/// read unfolded patches (a linear layer on them), the others are [`TapConv`]s (for these
/// sizes, forward and backward, about half the time of burn's `Conv2d` on its CPU backend).
#[derive(Module, Debug)]
pub struct ConvNet {
    patch: Option<Linear>,
    patch_side: usize,
    convs: Vec<TapConv>,
    fc: Linear,
}

impl ConvNet {
    /// `[N, C, H, W]` → `[N, embed]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let [n, c, h, w] = x.dims();
        self.trunk(x.permute([0, 2, 3, 1]).reshape([n, h * w, c]))
    }

    /// Patches `[N·P², C·k²]` of `n` images → `[N, embed]`. `None` when this trunk reads
    /// pixels.
    pub fn forward_patches(&self, rows: Tensor<2>, n: usize) -> Option<Tensor<2>> {
        let patch = self.patch.as_ref()?;
        let y = relu(patch.forward(rows));
        let [_, c] = y.dims();
        let p = self.patch_side;
        Some(self.trunk(y.reshape([n, p * p, c])))
    }

    /// Channels-last maps `[N, H·W, C]` (row-major) through the convolutions and the linear
    /// layer (its inputs ordered position-major).
    fn trunk(&self, x: Tensor<3>) -> Tensor<2> {
        let x = self.convs.iter().fold(x, |x, c| relu(c.forward(x)));
        let [n, p, c] = x.dims();
        self.fc.forward(x.reshape([n, p * c]))
    }
}

/// LiDAR 1-D convolutions and a linear layer, on channels-last maps: the first convolution
/// may read unfolded patches (a linear layer on them), the others are [`TapConv`]s (for these
/// sizes, forward and backward, about half the time of burn's `Conv1d` on its CPU backend).
#[derive(Module, Debug)]
pub struct LidarNet {
    patch: Option<Linear>,
    patch_len: usize,
    convs: Vec<TapConv>,
    fc: Linear,
}

impl LidarNet {
    /// `[N, 3, 222]` → `[N, embed]`.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<2> {
        self.trunk(x.swap_dims(1, 2))
    }

    /// Patches `[N·P, 3·k]` of `n` scans → `[N, embed]`. `None` when this trunk reads
    /// points.
    pub fn forward_patches(&self, rows: Tensor<2>, n: usize) -> Option<Tensor<2>> {
        let patch = self.patch.as_ref()?;
        let y = relu(patch.forward(rows));
        let [_, c] = y.dims();
        Some(self.trunk(y.reshape([n, self.patch_len, c])))
    }

    /// Channels-last `[N, L, C]` through the convolutions and the linear layer (its inputs
    /// ordered position-major).
    fn trunk(&self, x: Tensor<3>) -> Tensor<2> {
        let x = self.convs.iter().fold(x, |x, c| relu(c.forward(x)));
        let [n, l, c] = x.dims();
        self.fc.forward(x.reshape([n, l * c]))
    }
}

/// Embeddings of each observation, summed, through a single-layer LSTM along each crop
/// (initial state zero), run by [`lstm_sequence`].
#[derive(Module, Debug)]
pub struct NavEncoder {
    image: Option<ImageNet>,
    lidar: Option<LidarNet>,
    prev_action: Mlp,
    bump: Mlp,
    goal: Mlp,
    lstm: Lstm,
    features: usize,
}

impl NavEncoder {
    /// The embedding sum of every step, `[B·T, embed]`.
    pub(crate) fn embed(&self, input: &NavInput) -> Tensor<2> {
        let mut e = self.prev_action.forward(input.prev_action.clone())
            + self.bump.forward(input.bumped.clone())
            + self.goal.forward(input.goal.clone());
        let n = input.batch * input.crop_len;
        if let Some(net) = &self.image {
            let image = match (net, &input.images, &input.image_patches) {
                (_, Some(x), _) => Some(net.forward(x.clone())),
                (ImageNet::Convs(convs), None, Some(rows)) => {
                    convs.forward_patches(rows.clone(), n)
                }
                _ => None,
            };
            if let Some(image) = image {
                e = e + image;
            }
        }
        if let Some(net) = &self.lidar {
            let lidar = match (&input.lidar, &input.lidar_patches) {
                (Some(x), _) => Some(net.forward(x.clone())),
                (None, Some(rows)) => net.forward_patches(rows.clone(), n),
                _ => None,
            };
            if let Some(lidar) = lidar {
                e = e + lidar;
            }
        }
        e
    }

    /// Runs `input` (`B` sequences of `T` steps) on from LSTM `state` (`None`: zero), giving
    /// features `[B·T, lstm]` and the state after the last step: for acting one step at a time.
    pub fn forward_with_state(
        &self,
        input: &NavInput,
        state: Option<LstmState<2>>,
    ) -> (Tensor<2>, LstmState<2>) {
        let e = self.embed(input);
        let [n, d] = e.dims();
        let e = e.reshape([input.batch, input.crop_len, d]);
        let (out, state) = lstm_sequence(&self.lstm, e, state);
        (out.reshape([n, self.features]), state)
    }

    /// The LSTM alone over embeddings `[B, T, embed]` from `state` (`None`: zero): outputs
    /// `[B, T, lstm]` and the state after the last step.
    pub(crate) fn recur(
        &self,
        e: Tensor<3>,
        state: Option<LstmState<2>>,
    ) -> (Tensor<3>, LstmState<2>) {
        lstm_sequence(&self.lstm, e, state)
    }
}

impl Encoder for NavEncoder {
    type Input = NavInput;

    fn features(&self) -> usize {
        self.features
    }

    /// `B × T` steps → `[B·T, lstm]`, each crop from a zero state. With a burn-in of `n`
    /// steps, the first `n` of each crop run detached: their features and the state after
    /// them carry no gradient, so the LSTM learns only from the steps after them.
    fn forward(&self, input: &NavInput) -> Tensor<2> {
        let n = input.burn_in;
        if n == 0 {
            return self.forward_with_state(input, None).0;
        }
        let e = self.embed(input);
        let [rows, d] = e.dims();
        let (b, t) = (input.batch, input.crop_len);
        let e = e.reshape([b, t, d]);
        let (warm, state) = lstm_sequence(&self.lstm, e.clone().narrow(1, 0, n).detach(), None);
        let state = LstmState::new(state.cell.detach(), state.hidden.detach());
        let (rest, _) = lstm_sequence(&self.lstm, e.narrow(1, n, t - n), Some(state));
        Tensor::cat(vec![warm.detach(), rest], 1).reshape([rows, self.features])
    }
}
