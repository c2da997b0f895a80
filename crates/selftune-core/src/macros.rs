//! The crate's private macros: a tiny bit set for the per-step flag types (no
//! dependency on `bitflags`) and the method forwarding of the `&mut T` and
//! `Box<T>` impls.

macro_rules! flag_set {
    (
        $(#[$meta:meta])*
        pub struct $name:ident: $repr:ty {
            $( $(#[$fmeta:meta])* $flag:ident = $bit:expr, )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
        pub struct $name($repr);

        impl $name {
            /// No flag set.
            pub const NONE: Self = Self(0);
            $( $(#[$fmeta])* pub const $flag: Self = Self(1 << $bit); )*

            /// The raw bits.
            pub const fn bits(self) -> $repr {
                self.0
            }
            /// Whether every flag of `other` is set.
            pub const fn contains(self, other: Self) -> bool {
                self.0 & other.0 == other.0
            }
            /// Whether any flag of `other` is set.
            pub const fn intersects(self, other: Self) -> bool {
                self.0 & other.0 != 0
            }
            /// Whether no flag is set.
            pub const fn is_empty(self) -> bool {
                self.0 == 0
            }
            /// Sets the flags of `other`.
            pub fn insert(&mut self, other: Self) {
                self.0 |= other.0;
            }
            /// Clears the flags of `other`.
            pub fn remove(&mut self, other: Self) {
                self.0 &= !other.0;
            }
            /// The names of the flags that are set, in bit order.
            pub fn names(self) -> impl Iterator<Item = &'static str> {
                const ALL: &[(&str, $repr)] = &[$( (stringify!($flag), 1 << $bit) ),*];
                ALL.iter().filter(move |(_, b)| self.0 & b != 0).map(|(n, _)| *n)
            }
        }

        impl core::ops::BitOr for $name {
            type Output = Self;
            fn bitor(self, rhs: Self) -> Self {
                Self(self.0 | rhs.0)
            }
        }

        impl core::ops::BitOrAssign for $name {
            fn bitor_assign(&mut self, rhs: Self) {
                self.0 |= rhs.0;
            }
        }
    };
}

pub(crate) use flag_set;

/// Forwards each listed trait method to `**self`, one signature a line.
macro_rules! forward_methods {
    () => {};
    (fn $name:ident(&self $(, $arg:ident: $ty:ty)*) $(-> $ret:ty)?; $($rest:tt)*) => {
        fn $name(&self $(, $arg: $ty)*) $(-> $ret)? {
            (**self).$name($($arg),*)
        }
        $crate::macros::forward_methods!($($rest)*);
    };
    (fn $name:ident(&mut self $(, $arg:ident: $ty:ty)*) $(-> $ret:ty)?; $($rest:tt)*) => {
        fn $name(&mut self $(, $arg: $ty)*) $(-> $ret)? {
            (**self).$name($($arg),*)
        }
        $crate::macros::forward_methods!($($rest)*);
    };
}

pub(crate) use forward_methods;

/// A trait's error trait (`kind()`) and its `#[non_exhaustive]` kind enum,
/// whose variants carry their `Display` message, with `core::error::Error`
/// and the error trait's impls for the kind itself and for `Infallible`.
macro_rules! error_kind {
    (
        $(#[$tmeta:meta])*
        pub trait $error:ident;
        $(#[$meta:meta])*
        pub enum $kind:ident {
            $( $(#[$vmeta:meta])* $variant:ident => $message:literal, )*
        }
    ) => {
        $(#[$tmeta])*
        pub trait $error: core::fmt::Debug + core::fmt::Display {
            /// The kind of error, for generic code.
            fn kind(&self) -> $kind;
        }

        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[non_exhaustive]
        pub enum $kind {
            $( $(#[$vmeta])* $variant, )*
        }

        impl $error for core::convert::Infallible {
            fn kind(&self) -> $kind {
                match *self {}
            }
        }

        impl $error for $kind {
            fn kind(&self) -> $kind {
                *self
            }
        }

        impl core::fmt::Display for $kind {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str(match self {
                    $( $kind::$variant => $message, )*
                })
            }
        }

        impl core::error::Error for $kind {}
    };
}

pub(crate) use error_kind;
