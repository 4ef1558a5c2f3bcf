/* occlusionmatte.sl - a matte surface whose ambient light is darkened by
 * ambient occlusion: the fraction of a cosine-weighted hemisphere of rays that
 * hits something within maxdist (ray traced; samples rays per point).
 */

surface
occlusionmatte(
    float Ka = 1;
    float Kd = 1;
    float samples = 64;
    float maxdist = 1e30)
{
    normal Nf = faceforward(normalize(N), I);
    float occ = occlusion(P, Nf, samples, "maxdist", maxdist);

    Oi = Os;
    Ci = Os * Cs * (Ka * (1 - occ) * ambient() + Kd * diffuse(Nf));
}
