//! [`MatrixView`]: a read-only view of an estimator's square matrix, so that no
//! faer type appears in this crate's public API.

use alloc::vec;
use alloc::vec::Vec;
use core::fmt;
use core::ops::Index;

use faer::Mat;
use selftune_core::Scalar;

/// A read-only view of an `n × n` matrix held by an estimator (the covariance
/// `P` of [`Rls`](crate::Rls) and [`KalmanEstimator`](crate::KalmanEstimator),
/// the factor `U` of [`UdRls`](crate::UdRls)).
///
/// The storage is column-major; [`column`](Self::column) borrows one column,
/// `view[(i, j)]` reads an element and [`copy_row_major`](Self::copy_row_major)
/// copies the whole matrix. The view does not expose the linear-algebra crate
/// the estimators use inside.
///
/// # Examples
///
/// ```
/// use selftune_rls::Rls;
///
/// let est = Rls::builder(2).initial_covariance(&[4.0, 1.0, 1.0, 2.0]).build()?;
/// let p = est.covariance_matrix();
/// assert_eq!((p.nrows(), p.ncols()), (2, 2));
/// assert_eq!(p[(0, 1)], 1.0);
/// assert_eq!(p.column(1), &[1.0, 2.0]);
/// let mut row_major = [0.0; 4];
/// p.copy_row_major(&mut row_major);
/// assert_eq!(row_major, [4.0, 1.0, 1.0, 2.0]);
/// # Ok::<(), selftune_rls::BuildError>(())
/// ```
#[derive(Clone, Copy)]
pub struct MatrixView<'a, T> {
    inner: &'a Mat<T>,
}

impl<'a, T: Scalar> MatrixView<'a, T> {
    pub(crate) fn new(inner: &'a Mat<T>) -> Self {
        Self { inner }
    }

    /// The number of rows.
    pub fn nrows(&self) -> usize {
        self.inner.nrows()
    }

    /// The number of columns.
    pub fn ncols(&self) -> usize {
        self.inner.ncols()
    }

    /// Column `j` as a slice of `nrows()` values.
    ///
    /// # Panics
    ///
    /// If `j ≥ ncols()`.
    #[track_caller]
    pub fn column(&self, j: usize) -> &'a [T] {
        assert!(j < self.ncols(), "column {j} out of range");
        self.inner.col_as_slice(j)
    }

    /// The element in row `i`, column `j`.
    ///
    /// # Panics
    ///
    /// If `i ≥ nrows()` or `j ≥ ncols()`.
    #[track_caller]
    pub fn get(&self, i: usize, j: usize) -> T {
        self.column(j)[i]
    }

    /// Copies the matrix into `out`, row-major.
    ///
    /// # Panics
    ///
    /// If `out.len() != nrows()·ncols()`.
    #[track_caller]
    pub fn copy_row_major(&self, out: &mut [T]) {
        let (m, n) = (self.nrows(), self.ncols());
        assert_eq!(out.len(), m * n, "the output must hold nrows·ncols values");
        for j in 0..n {
            for (i, &v) in self.inner.col_as_slice(j).iter().enumerate() {
                out[i * n + j] = v;
            }
        }
    }

    /// The matrix as a row-major `Vec` (allocates).
    pub fn to_row_major(&self) -> Vec<T> {
        let mut out = vec![T::zero(); self.nrows() * self.ncols()];
        self.copy_row_major(&mut out);
        out
    }
}

impl<T: Scalar> Index<(usize, usize)> for MatrixView<'_, T> {
    type Output = T;

    /// # Panics
    ///
    /// If the index is out of range.
    #[track_caller]
    fn index(&self, (i, j): (usize, usize)) -> &T {
        &self.column(j)[i]
    }
}

impl<T: Scalar> fmt::Debug for MatrixView<'_, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut rows = f.debug_list();
        for i in 0..self.nrows() {
            let row: Vec<T> = (0..self.ncols()).map(|j| self.get(i, j)).collect();
            rows.entry(&row);
        }
        rows.finish()
    }
}
